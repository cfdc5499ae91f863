// filters.tunnelring: the segment rings of a shield tunnel. Adds, for every
// point, the number of the ring holding it (Ring) and, for a point of the
// lining, the number of its segment in that ring (Segment).
#pragma once

#include <pdal/Filter.hpp>
#include <pdal/Streamable.hpp>

#include <memory>
#include <string>

namespace pdal
{

struct TunnelRingArgs;

class PDAL_DLL TunnelRingFilter : public Filter, public Streamable
{
public:
    TunnelRingFilter();
    ~TunnelRingFilter();

    std::string getName() const override;

private:
    std::unique_ptr<TunnelRingArgs> m_args;

    void addArgs(ProgramArgs& args) override;
    void initialize() override;
    void addDimensions(PointLayoutPtr layout) override;
    void filter(PointView& view) override;
    bool processOne(PointRef& point) override;
    void done(PointTableRef table) override;

    // Labels rows [0, n) of the scratch buffers in one C ABI call.
    void label(size_t n);
    // Writes row i of the last label() into the point's dimensions.
    void store(PointRef& point, size_t i);

    TunnelRingFilter& operator=(const TunnelRingFilter&) = delete;
    TunnelRingFilter(const TunnelRingFilter&) = delete;
};

} // namespace pdal
