// filters.tunnelregister: the scan→BIM rigid transform from control pairs by
// SVD (paper §3.1), applied to every point, with its quality in metadata.
#pragma once

#include <pdal/Filter.hpp>
#include <pdal/Streamable.hpp>

#include <memory>
#include <string>

namespace pdal
{

struct TunnelRegisterArgs;

class PDAL_DLL TunnelRegisterFilter : public Filter, public Streamable
{
public:
    TunnelRegisterFilter();
    ~TunnelRegisterFilter();

    std::string getName() const override;

private:
    std::unique_ptr<TunnelRegisterArgs> m_args;

    void addArgs(ProgramArgs& args) override;
    void initialize() override;
    void ready(PointTableRef table) override;
    void filter(PointView& view) override;
    bool processOne(PointRef& point) override;

    TunnelRegisterFilter& operator=(const TunnelRegisterFilter&) = delete;
    TunnelRegisterFilter(const TunnelRegisterFilter&) = delete;
};

} // namespace pdal
