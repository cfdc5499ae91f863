#include "TunnelStationFilter.hpp"
#include "TunnelscanAbi.hpp"

#include <pdal/PointView.hpp>
#include <pdal/util/ProgramArgs.hpp>

#include <cmath>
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

namespace
{
const double kNaN = std::numeric_limits<double>::quiet_NaN();
}

struct TunnelStationArgs
{
    std::string piles;
    std::string alignmentFile;
    std::string alignmentName;
    std::string profilePath;
    std::string planeName;
    double maxDistance = 50.0;

    uint32_t plane = TUNNELSCAN_PLANE_NORMAL;
    tunnelscan_abi::Alignment alignment;
    tunnelscan_abi::Profile profile;

    Dimension::Id station = Dimension::Id::Unknown;
    Dimension::Id lateral = Dimension::Id::Unknown;
    Dimension::Id vertical = Dimension::Id::Unknown;
    Dimension::Id deviation = Dimension::Id::Unknown;

    std::vector<double> xyz;
    std::vector<tunnelscan_location> locations;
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
    args.add("plane", "Section plane: 'normal' (normal to the centreline "
        "tangent, the default) or 'vertical'", m_args->planeName,
        std::string("normal"));
    args.add("max_distance", "Points farther than this (metres) from the "
        "centreline get NaN and are counted in metadata 'flagged' (as "
        "`tunnelscan deviation --max-distance`); 0 = no limit",
        m_args->maxDistance, 50.0);
}

void TunnelStationFilter::initialize()
{
    if (m_args->piles.empty() == m_args->alignmentFile.empty())
        throwError("Give exactly one of option 'piles' (a CSV of "
            "station,x,y,z) or option 'alignment' (piles, LandXML or IFC).");
    if (!tunnelscan_abi::parsePlane(m_args->planeName, m_args->plane))
        throwError("Option 'plane' must be 'normal' or 'vertical', not '" +
            m_args->planeName + "'.");
    if (!(m_args->maxDistance >= 0.0) || !std::isfinite(m_args->maxDistance))
        throwError("Option 'max_distance' must be a finite number >= 0, not " +
            std::to_string(m_args->maxDistance) + ".");

    tunnelscan_alignment* a = nullptr;
    const bool piles = !m_args->piles.empty();
    const std::string& file = piles ? m_args->piles : m_args->alignmentFile;
    const std::string& name = m_args->alignmentName;
    if (tunnelscan_alignment_from_file(file.c_str(),
            name.empty() ? nullptr : name.c_str(), &a) != TUNNELSCAN_STATUS_OK)
        throwError(std::string("Option '") + (piles ? "piles" : "alignment") +
            "': " + tunnelscan_abi::lastError());
    m_args->alignment.reset(a);

    if (!m_args->profilePath.empty())
    {
        tunnelscan_profile* p = nullptr;
        if (tunnelscan_profile_from_toml(m_args->profilePath.c_str(), &p) !=
                TUNNELSCAN_STATUS_OK)
            throwError("Option 'profile': " + tunnelscan_abi::lastError());
        m_args->profile.reset(p);
    }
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
    tunnelscan_status status;
    if (a.profile)
    {
        a.deviations.resize(n);
        status = tunnelscan_deviation_d(a.alignment.get(), a.profile.get(),
            a.xyz.data(), n, 0, a.plane, a.deviations.data(), nullptr);
    }
    else
    {
        a.locations.resize(n);
        status = tunnelscan_alignment_locate_d(a.alignment.get(), a.xyz.data(),
            n, 0, a.plane, a.locations.data(), nullptr);
    }
    if (status != TUNNELSCAN_STATUS_OK)
        throwError(tunnelscan_abi::lastError());
}

void TunnelStationFilter::store(PointRef& point, size_t i)
{
    TunnelStationArgs& a = *m_args;
    double s, u, v, d = kNaN;
    if (a.profile)
    {
        const tunnelscan_point_deviation& r = a.deviations[i];
        s = r.station; u = r.lateral; v = r.vertical; d = r.deviation;
    }
    else
    {
        const tunnelscan_location& r = a.locations[i];
        s = r.station; u = r.lateral; v = r.vertical;
    }
    if (!std::isfinite(s) ||
        (a.maxDistance > 0.0 && std::hypot(u, v) > a.maxDistance))
    {
        s = u = v = d = kNaN;
        ++a.flagged;
    }
    point.setField(a.station, s);
    point.setField(a.lateral, u);
    point.setField(a.vertical, v);
    if (a.profile)
        point.setField(a.deviation, d);
    ++a.points;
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
