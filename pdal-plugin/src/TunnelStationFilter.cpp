#include "TunnelStationFilter.hpp"
#include "TunnelscanAbi.hpp"

#include <pdal/PointView.hpp>
#include <pdal/util/ProgramArgs.hpp>

#include <limits>
#include <vector>

namespace pdal
{

static StaticPluginInfo const s_info
{
    "filters.tunnelstation",
    "Station, section coordinates (Lateral, Vertical) and signed deviation from "
    "the design intrados of every point, against a tunnel centreline (tunnelscan)",
    "https://github.com/tunnelscan/tunnelscan#pdal-plugin"
};

CREATE_SHARED_STAGE(TunnelStationFilter, s_info)

struct TunnelStationArgs
{
    std::string piles;
    std::string alignmentFile;
    std::string alignmentName;
    std::string profilePath;
    std::string planeName;
    // Not given: no limit (the library's: a deviator flags no point by
    // distance unless given one, `INFINITY` in the C ABI).
    double maxDistance = tunnelscan_max_distance_default();

    uint32_t plane = TUNNELSCAN_PLANE_NORMAL;
    tunnelscan_abi::Alignment alignment;
    tunnelscan_abi::Profile profile;

    Dimension::Id station = Dimension::Id::Unknown;
    Dimension::Id lateral = Dimension::Id::Unknown;
    Dimension::Id vertical = Dimension::Id::Unknown;
    Dimension::Id deviation = Dimension::Id::Unknown;

    // Stream mode: one point per call, the warm start kept in the handle.
    tunnelscan_abi::Deviator cursor;

    std::vector<double> xyz;
    std::vector<tunnelscan_point_deviation> deviations;

    point_count_t points = 0;
    point_count_t flagged = 0;
};

TunnelStationFilter::TunnelStationFilter() : m_args(new TunnelStationArgs)
{}

TunnelStationFilter::~TunnelStationFilter()
{}

std::string TunnelStationFilter::getName() const
{
    return s_info.name;
}

void TunnelStationFilter::addArgs(ProgramArgs& args)
{
    args.add("piles", "Centreline piles CSV (header station,x,y,z), in the "
        "point cloud's coordinate system", m_args->piles);
    args.add("alignment", "Centreline file instead of 'piles': piles CSV, "
        "LandXML 1.2 or IFC 4.3 (recognised by content), in metres",
        m_args->alignmentFile);
    args.add("alignment_name", "The alignment to use when the 'alignment' "
        "file holds several", m_args->alignmentName);
    args.add("profile", "Design profile TOML (tunnelscan PROFILE.toml); "
        "without it no Deviation is computed", m_args->profilePath);
    // The library's default cutting plane is its slab's.
    args.add("plane", "Section plane: 'normal' (normal to the centreline "
        "tangent) or 'vertical'", m_args->planeName,
        tunnelscan_abi::planeName(tunnelscan_slab_params_default().plane));
    args.add("max_distance", "Points farther than this (metres, > 0) from "
        "the centreline get NaN and are counted in metadata 'flagged' (as "
        "`tunnelscan deviation --max-distance`, whose default it takes)",
        m_args->maxDistance, tunnelscan_max_distance_default());
}

void TunnelStationFilter::initialize()
{
    TunnelStationArgs& a = *m_args;
    a.plane = tunnelscan_abi::parsePlane(getName(), a.planeName);
    a.alignment = tunnelscan_abi::readAlignment(getName(), a.piles,
        a.alignmentFile, a.alignmentName);
    if (!a.profilePath.empty())
    {
        tunnelscan_profile* p = nullptr;
        tunnelscan_abi::check(tunnelscan_profile_from_toml(a.profilePath.c_str(),
            &p), getName(), "Option 'profile'");
        a.profile.reset(p);
    }
    // The library checks max_distance (> 0) and names it.
    tunnelscan_deviator* d = nullptr;
    tunnelscan_abi::check(tunnelscan_deviator_new(a.alignment.get(),
        a.profile.get(), a.plane, a.maxDistance, &d), getName());
    a.cursor.reset(d);
}

void TunnelStationFilter::addDimensions(PointLayoutPtr layout)
{
    m_args->station = layout->registerOrAssignDim("Station", Dimension::Type::Double);
    m_args->lateral = layout->registerOrAssignDim("Lateral", Dimension::Type::Double);
    m_args->vertical = layout->registerOrAssignDim("Vertical", Dimension::Type::Double);
    if (m_args->profile)
        m_args->deviation = layout->registerOrAssignDim("Deviation",
            Dimension::Type::Double);
}

void TunnelStationFilter::compute(size_t n)
{
    TunnelStationArgs& a = *m_args;
    a.deviations.resize(n);
    size_t flagged = 0;
    const tunnelscan_status status = n == 1
        ? tunnelscan_deviator_run_d(a.cursor.get(), a.xyz.data(), 1, 0,
              a.deviations.data(), &flagged)
        : tunnelscan_deviation_d(a.alignment.get(), a.profile.get(),
              a.xyz.data(), n, 0, a.plane, a.maxDistance, a.deviations.data(),
              &flagged);
    tunnelscan_abi::check(status, getName());
    a.flagged += flagged;
    a.points += n;
}

void TunnelStationFilter::store(PointRef& point, size_t i)
{
    TunnelStationArgs& a = *m_args;
    const tunnelscan_point_deviation& r = a.deviations[i];
    point.setField(a.station, r.station);
    point.setField(a.lateral, r.u);
    point.setField(a.vertical, r.v);
    if (a.profile)
        point.setField(a.deviation, r.deviation);
}

void TunnelStationFilter::filter(PointView& view)
{
    TunnelStationArgs& a = *m_args;
    PointRef point = view.point(0);
    for (PointId begin = 0; begin < view.size(); begin += tunnelscan_abi::kBatch)
    {
        const size_t n = std::min<size_t>(tunnelscan_abi::kBatch, view.size() - begin);
        tunnelscan_abi::gatherXyz(view, begin, n, a.xyz);
        compute(n);
        for (size_t i = 0; i < n; ++i)
        {
            point.setPointId(begin + i);
            store(point, i);
        }
    }
}

bool TunnelStationFilter::processOne(PointRef& point)
{
    TunnelStationArgs& a = *m_args;
    tunnelscan_abi::gatherXyz(point, a.xyz);
    compute(1);
    store(point, 0);
    return true;
}

void TunnelStationFilter::done(PointTableRef)
{
    getMetadata().add("points", m_args->points);
    getMetadata().add("flagged", m_args->flagged);
}

} // namespace pdal
