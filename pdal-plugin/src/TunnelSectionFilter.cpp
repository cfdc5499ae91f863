#include "TunnelSectionFilter.hpp"
#include "TunnelscanAbi.hpp"

#include <pdal/PointView.hpp>
#include <pdal/util/ProgramArgs.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace pdal
{

static StaticPluginInfo const s_info
{
    "filters.tunnelsection",
    "Keeps the points within a slab around the tunnel's section planes at "
    "given stations and adds their section coordinates (tunnelscan)",
    "https://github.com/tunnelscan/tunnelscan#pdal-plugin"
};

CREATE_SHARED_STAGE(TunnelSectionFilter, s_info)

struct TunnelSectionArgs
{
    std::string piles;
    std::string alignmentFile;
    std::string alignmentName;
    std::vector<double> stations;
    double every = 0.0;
    double from = std::nan("");
    double to = std::nan("");
    double thickness = 0.05;
    double extent = 50.0;
    std::string planeName;

    uint32_t plane = TUNNELSCAN_PLANE_NORMAL;
    tunnelscan_abi::Alignment alignment;

    Dimension::Id station = Dimension::Id::Unknown;
    Dimension::Id sectionU = Dimension::Id::Unknown;
    Dimension::Id sectionV = Dimension::Id::Unknown;
    Dimension::Id sectionIndex = Dimension::Id::Unknown;

    std::vector<double> xyz;
    std::vector<int64_t> slab;
    std::vector<tunnelscan_section_point> coords;
    std::vector<size_t> hitIndices;
    std::vector<tunnelscan_section_point> hitPoints;

    point_count_t points = 0;
    std::vector<point_count_t> kept;
};

TunnelSectionFilter::TunnelSectionFilter() : m_args(new TunnelSectionArgs)
{}

TunnelSectionFilter::~TunnelSectionFilter()
{}

std::string TunnelSectionFilter::getName() const
{
    return s_info.name;
}

void TunnelSectionFilter::addArgs(ProgramArgs& args)
{
    args.add("piles", "Centreline piles CSV (header station,x,y,z), in the "
        "point cloud's coordinate system", m_args->piles);
    args.add("alignment", "Centreline file instead of 'piles': piles CSV, "
        "LandXML 1.2 or IFC 4.3 (recognised by content), in metres",
        m_args->alignmentFile);
    args.add("alignment_name", "The alignment to use when the 'alignment' "
        "file holds several", m_args->alignmentName);
    args.add("stations", "Stations (metres of chainage) to cut, e.g. "
        "[120.5, 250]", m_args->stations);
    args.add("every", "Cut every this many metres (instead of 'stations'), "
        "from 'from' to 'to'", m_args->every, 0.0);
    args.add("from", "First station for 'every' (default: the alignment's "
        "start)", m_args->from, std::nan(""));
    args.add("to", "Last station for 'every' (default: the alignment's end)",
        m_args->to, std::nan(""));
    args.add("thickness", "Slab thickness across the section plane, metres",
        m_args->thickness, 0.05);
    args.add("extent", "Keep only points within this distance (metres) of "
        "the centreline point of the section, so a plane through a curve "
        "does not pick up the tunnel again far away", m_args->extent, 50.0);
    args.add("plane", "Section plane: 'normal' (normal to the centreline "
        "tangent, the default) or 'vertical'", m_args->planeName,
        std::string("normal"));
}

void TunnelSectionFilter::initialize()
{
    TunnelSectionArgs& a = *m_args;
    if (a.piles.empty() == a.alignmentFile.empty())
        throwError("Give exactly one of option 'piles' (a CSV of "
            "station,x,y,z) or option 'alignment' (piles, LandXML or IFC).");
    if (!tunnelscan_abi::parsePlane(a.planeName, a.plane))
        throwError("Option 'plane' must be 'normal' or 'vertical', not '" +
            a.planeName + "'.");
    if (!(a.thickness > 0.0) || !std::isfinite(a.thickness))
        throwError("Option 'thickness' must be a finite number > 0.");
    if (!(a.extent > 0.0) || !std::isfinite(a.extent))
        throwError("Option 'extent' must be a finite number > 0.");
    if (a.stations.empty() == (a.every == 0.0))
        throwError("Give exactly one of option 'stations' (a list) or "
            "option 'every' (a spacing in metres).");
    if (!a.stations.empty() && (!std::isnan(a.from) || !std::isnan(a.to)))
        throwError("Options 'from' and 'to' go with 'every', not with "
            "'stations'.");
    if (!(a.every >= 0.0) || !std::isfinite(a.every))
        throwError("Option 'every' must be a finite number > 0.");

    tunnelscan_alignment* al = nullptr;
    const bool piles = !a.piles.empty();
    const std::string& file = piles ? a.piles : a.alignmentFile;
    if (tunnelscan_alignment_from_file(file.c_str(), a.alignmentName.empty() ?
            nullptr : a.alignmentName.c_str(), &al) != TUNNELSCAN_STATUS_OK)
        throwError(std::string("Option '") + (piles ? "piles" : "alignment") +
            "': " + tunnelscan_abi::lastError());
    a.alignment.reset(al);
    double start = 0.0, end = 0.0;
    if (tunnelscan_alignment_range(al, &start, &end) != TUNNELSCAN_STATUS_OK)
        throwError(tunnelscan_abi::lastError());

    if (a.every > 0.0)
    {
        const double from = std::isnan(a.from) ? start : a.from;
        const double to = std::isnan(a.to) ? end : a.to;
        if (from < start || to > end || from > to)
            throwError("Options 'from'/'to' must satisfy " +
                std::to_string(start) + " <= from <= to <= " +
                std::to_string(end) + " (the alignment's range).");
        // Stations from + k·every, k = 0, 1, …, up to `to` (within 1 µm).
        for (size_t k = 0;; ++k)
        {
            const double s = from + static_cast<double>(k) * a.every;
            if (s > to + 1e-6)
                break;
            a.stations.push_back(std::min(s, to));
        }
    }
    for (double s : a.stations)
        if (!(s >= start && s <= end))
            throwError("Option 'stations': station " + std::to_string(s) +
                " is outside the alignment's range [" + std::to_string(start) +
                ", " + std::to_string(end) + "].");
    std::sort(a.stations.begin(), a.stations.end());
    a.kept.assign(a.stations.size(), 0);
}

void TunnelSectionFilter::addDimensions(PointLayoutPtr layout)
{
    m_args->station = layout->registerOrAssignDim("Station", Dimension::Type::Double);
    m_args->sectionU = layout->registerOrAssignDim("SectionU", Dimension::Type::Double);
    m_args->sectionV = layout->registerOrAssignDim("SectionV", Dimension::Type::Double);
    m_args->sectionIndex = layout->registerOrAssignDim("SectionIndex",
        Dimension::Type::Unsigned32);
}

void TunnelSectionFilter::classify(size_t n)
{
    TunnelSectionArgs& a = *m_args;
    a.slab.assign(n, -1);
    a.coords.resize(n);
    a.hitIndices.resize(n);
    a.hitPoints.resize(n);
    for (size_t k = 0; k < a.stations.size(); ++k)
    {
        const tunnelscan_slab_params params{a.stations[k], a.thickness,
            a.extent, a.plane};
        size_t hits = 0;
        if (tunnelscan_slab_extract_d(a.alignment.get(), nullptr, &params,
                a.xyz.data(), n, 0, a.hitIndices.data(), a.hitPoints.data(), n,
                &hits) != TUNNELSCAN_STATUS_OK)
            throwError(tunnelscan_abi::lastError());
        for (size_t h = 0; h < hits; ++h)
        {
            const size_t i = a.hitIndices[h];
            if (a.slab[i] < 0)
            {
                a.slab[i] = static_cast<int64_t>(k);
                a.coords[i] = a.hitPoints[h];
            }
        }
    }
}

bool TunnelSectionFilter::store(PointRef& point, size_t i)
{
    TunnelSectionArgs& a = *m_args;
    ++a.points;
    if (a.slab[i] < 0)
        return false;
    const size_t k = static_cast<size_t>(a.slab[i]);
    ++a.kept[k];
    point.setField(a.station, a.stations[k]);
    point.setField(a.sectionU, a.coords[i].u);
    point.setField(a.sectionV, a.coords[i].v);
    point.setField(a.sectionIndex, static_cast<uint32_t>(k));
    return true;
}

PointViewSet TunnelSectionFilter::run(PointViewPtr view)
{
    TunnelSectionArgs& a = *m_args;
    PointViewPtr out = view->makeNew();
    PointRef point = view->point(0);
    for (PointId begin = 0; begin < view->size(); begin += tunnelscan_abi::kBatch)
    {
        const size_t n = std::min<size_t>(tunnelscan_abi::kBatch, view->size() - begin);
        tunnelscan_abi::gatherXyz(*view, begin, n, a.xyz);
        classify(n);
        for (size_t i = 0; i < n; ++i)
        {
            point.setPointId(begin + i);
            if (store(point, i))
                out->appendPoint(*view, begin + i);
        }
    }
    PointViewSet set;
    set.insert(out);
    return set;
}

bool TunnelSectionFilter::processOne(PointRef& point)
{
    TunnelSectionArgs& a = *m_args;
    tunnelscan_abi::gatherXyz(point, a.xyz);
    classify(1);
    return store(point, 0);
}

void TunnelSectionFilter::done(PointTableRef)
{
    TunnelSectionArgs& a = *m_args;
    getMetadata().add("points", a.points);
    point_count_t total = 0;
    for (size_t k = 0; k < a.stations.size(); ++k)
    {
        MetadataNode s = getMetadata().addList("sections");
        s.add("index", static_cast<uint64_t>(k));
        s.add("station", a.stations[k]);
        s.add("points", a.kept[k]);
        total += a.kept[k];
    }
    getMetadata().add("kept", total);
}

} // namespace pdal
