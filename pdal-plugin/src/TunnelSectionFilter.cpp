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
    // The station list as the C ABI's tunnelscan_station_list takes it:
    // every 0 = no grid, from/to NaN = the alignment's ends.
    std::vector<double> stations;
    double every = 0.0;
    double from = std::nan("");
    double to = std::nan("");
    // The library's slab defaults, changed by the options thickness, extent
    // and plane.
    tunnelscan_slab_params slabParams = tunnelscan_slab_params_default();
    std::string planeName;

    tunnelscan_abi::Alignment alignment;
    tunnelscan_abi::Cutter cutter;

    Dimension::Id sectionStation = Dimension::Id::Unknown;
    Dimension::Id sectionU = Dimension::Id::Unknown;
    Dimension::Id sectionV = Dimension::Id::Unknown;
    Dimension::Id sectionIndex = Dimension::Id::Unknown;

    std::vector<double> xyz;
    std::vector<int64_t> slab;
    std::vector<tunnelscan_section_point> coords;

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
    const tunnelscan_slab_params defaults = tunnelscan_slab_params_default();
    args.add("stations", "Stations (metres of chainage) to cut, e.g. "
        "[120.5, 250]; may be combined with 'every' (as `tunnelscan section "
        "--at` with `--every`)", m_args->stations);
    args.add("every", "Also cut every this many metres, from 'from' to 'to' "
        "(0: no grid)", m_args->every, 0.0);
    args.add("from", "First station for 'every' (default: the alignment's "
        "start)", m_args->from, std::nan(""));
    args.add("to", "Last station for 'every' (default: the alignment's end)",
        m_args->to, std::nan(""));
    args.add("thickness", "Slab thickness across the section plane, metres",
        m_args->slabParams.thickness, defaults.thickness);
    args.add("extent", "Keep only points within this distance (metres) of "
        "the centreline point of the section, so a plane through a curve "
        "does not pick up the tunnel again far away", m_args->slabParams.extent,
        defaults.extent);
    args.add("plane", "Section plane: 'normal' (normal to the centreline "
        "tangent) or 'vertical'", m_args->planeName,
        tunnelscan_abi::planeName(defaults.plane));
}

void TunnelSectionFilter::initialize()
{
    TunnelSectionArgs& a = *m_args;
    a.slabParams.plane = tunnelscan_abi::parsePlane(getName(), a.planeName);
    a.alignment = tunnelscan_abi::readAlignment(getName(), a.piles,
        a.alignmentFile, a.alignmentName);

    // The station list and the slab have one rule for every front end (the
    // library's StationList and SliceOptions): the library checks them and
    // names the offending option and value.
    const tunnelscan_station_list list{a.stations.data(), a.stations.size(),
        a.every, a.from, a.to};
    const tunnelscan_slab_params& slab = a.slabParams;
    tunnelscan_cutter* c = nullptr;
    tunnelscan_abi::check(tunnelscan_cutter_new(a.alignment.get(), nullptr,
            &list, slab.thickness, slab.extent, slab.plane, &c), getName(),
        "Options 'stations'/'every'/'from'/'to'/'thickness'/'extent'");
    a.cutter.reset(c);
    size_t count = 0;
    tunnelscan_abi::check(tunnelscan_cutter_count(c, &count), getName());
    a.stations.assign(count, 0.0);
    for (size_t k = 0; k < count; ++k)
        tunnelscan_abi::check(tunnelscan_cutter_station(c, k, &a.stations[k]),
            getName());
    a.kept.assign(count, 0);
}

void TunnelSectionFilter::addDimensions(PointLayoutPtr layout)
{
    m_args->sectionStation = layout->registerOrAssignDim("SectionStation",
        Dimension::Type::Double);
    m_args->sectionU = layout->registerOrAssignDim("SectionU", Dimension::Type::Double);
    m_args->sectionV = layout->registerOrAssignDim("SectionV", Dimension::Type::Double);
    m_args->sectionIndex = layout->registerOrAssignDim("SectionIndex",
        Dimension::Type::Unsigned32);
}

void TunnelSectionFilter::classify(size_t n)
{
    TunnelSectionArgs& a = *m_args;
    a.slab.resize(n);
    a.coords.resize(n);
    tunnelscan_abi::check(tunnelscan_cutter_route_d(a.cutter.get(), a.xyz.data(),
        n, 0, a.slab.data(), a.coords.data()), getName());
}

bool TunnelSectionFilter::store(PointRef& point, size_t i)
{
    TunnelSectionArgs& a = *m_args;
    ++a.points;
    if (a.slab[i] < 0)
        return false;
    const size_t k = static_cast<size_t>(a.slab[i]);
    ++a.kept[k];
    point.setField(a.sectionStation, a.stations[k]);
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
