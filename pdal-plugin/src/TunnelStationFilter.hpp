// filters.tunnelstation: the scan-vs-BIM map. Adds, for every point, its
// station on the tunnel centreline, its section coordinates and (with a design
// profile) its signed deviation from the design intrados.
#pragma once

#include <pdal/Filter.hpp>
#include <pdal/Streamable.hpp>

#include <memory>
#include <string>

namespace pdal
{

struct TunnelStationArgs;

class PDAL_DLL TunnelStationFilter : public Filter, public Streamable
{
public:
    TunnelStationFilter();
    ~TunnelStationFilter();

    std::string getName() const override;

private:
    std::unique_ptr<TunnelStationArgs> m_args;

    void addArgs(ProgramArgs& args) override;
    void initialize() override;
    void addDimensions(PointLayoutPtr layout) override;
    void filter(PointView& view) override;
    bool processOne(PointRef& point) override;
    void done(PointTableRef table) override;

    // Computes rows [0, n) of the scratch buffers in one C ABI call.
    void compute(size_t n);
    // Writes row i of the last compute() into the point's dimensions.
    void store(PointRef& point, size_t i);

    TunnelStationFilter& operator=(const TunnelStationFilter&) = delete;
    TunnelStationFilter(const TunnelStationFilter&) = delete;
};

} // namespace pdal
