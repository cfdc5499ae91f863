// filters.tunnelsection: keeps only the points within a slab around the
// section planes at given stations, with their section coordinates.
#pragma once

#include <pdal/Filter.hpp>
#include <pdal/Streamable.hpp>

#include <memory>
#include <string>

namespace pdal
{

struct TunnelSectionArgs;

class PDAL_DLL TunnelSectionFilter : public Filter, public Streamable
{
public:
    TunnelSectionFilter();
    ~TunnelSectionFilter();

    std::string getName() const override;

private:
    std::unique_ptr<TunnelSectionArgs> m_args;

    void addArgs(ProgramArgs& args) override;
    void initialize() override;
    void addDimensions(PointLayoutPtr layout) override;
    PointViewSet run(PointViewPtr view) override;
    bool processOne(PointRef& point) override;
    void done(PointTableRef table) override;

    // Tests rows [0, n) of the scratch buffer against every slab, first
    // station first; fills the per-row slab index (or -1) and coordinates.
    void classify(size_t n);
    // Writes row i of the last classify() into the point; false if it is in
    // no slab.
    bool store(PointRef& point, size_t i);

    TunnelSectionFilter& operator=(const TunnelSectionFilter&) = delete;
    TunnelSectionFilter(const TunnelSectionFilter&) = delete;
};

} // namespace pdal
