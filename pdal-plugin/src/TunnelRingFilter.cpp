#include "TunnelRingFilter.hpp"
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
    "filters.tunnelring",
    "Ring and Segment numbers (uint32) of every point of a shield tunnel "
    "lined with segment rings, from a ring layout along a tunnel centreline "
    "and a circle profile (tunnelscan)",
    "https://github.com/tunnelscan/tunnelscan#pdal-plugin"
};

CREATE_SHARED_STAGE(TunnelRingFilter, s_info)

struct TunnelRingArgs
{
    std::string piles;
    std::string alignmentFile;
    std::string alignmentName;
    std::string profilePath;
    double ringWidth = std::nan("");
    double firstStation = std::nan("");
    int64_t firstRing = 1;
    std::string ringsPath;
    std::vector<double> jointsDeg;
    std::string planeName;
    // The library's defaults (tunnelscan_ring_options_default), changed by
    // the options band, bed_margin and plane.
    tunnelscan_ring_options options = tunnelscan_ring_options_default();

    tunnelscan_abi::Alignment alignment;
    tunnelscan_abi::Profile profile;
    tunnelscan_abi::RingLayout layout;
    // Stream mode: one point per call, the warm start kept in the handle.
    tunnelscan_abi::RingLabeller labeller;

    Dimension::Id ring = Dimension::Id::Unknown;
    Dimension::Id segment = Dimension::Id::Unknown;

    std::vector<double> xyz;
    std::vector<uint32_t> rings;
    std::vector<uint32_t> segments;

    point_count_t points = 0;
    point_count_t ringed = 0;
    point_count_t segmented = 0;
};

TunnelRingFilter::TunnelRingFilter() : m_args(new TunnelRingArgs)
{}

TunnelRingFilter::~TunnelRingFilter()
{}

std::string TunnelRingFilter::getName() const
{
    return s_info.name;
}

void TunnelRingFilter::addArgs(ProgramArgs& args)
{
    TunnelRingArgs& a = *m_args;
    const tunnelscan_ring_options defaults = tunnelscan_ring_options_default();
    args.add("piles", "Centreline piles CSV (header station,x,y,z), in the "
        "point cloud's coordinate system", a.piles);
    args.add("alignment", "Centreline file instead of 'piles': piles CSV, "
        "LandXML 1.2 or IFC 4.3 (recognised by content), in metres",
        a.alignmentFile);
    args.add("alignment_name", "The alignment to use when the 'alignment' "
        "file holds several", a.alignmentName);
    args.add("profile", "Design profile TOML with kind = \"circle\" (radius, "
        "lining_thickness, centre_height, invert)", a.profilePath);
    args.add("ring_width", "Ring width, metres: the regular layout's (with "
        "'first_station'), or the last ring's of a 'rings' log", a.ringWidth,
        std::nan(""));
    args.add("first_station", "Station of the first ring's start face, "
        "metres (regular layout, up to the alignment's end)", a.firstStation,
        std::nan(""));
    args.add("first_ring", "Number of the first ring (regular layout)",
        a.firstRing, int64_t(1));
    args.add("rings", "Ring build log CSV ring,station[,key_deg] instead of "
        "a regular layout: start-face stations, strictly increasing",
        a.ringsPath);
    args.add("joints_deg", "Segment joints, crown-based degrees (positive "
        "to the left, +u), e.g. [0, 60, 120, 180, 240, 300]; rotated by each "
        "ring's key_deg. Without joints no Segment is given", a.jointsDeg);
    args.add("plane", "Section plane: 'normal' (normal to the centreline "
        "tangent) or 'vertical'", a.planeName,
        tunnelscan_abi::planeName(defaults.plane));
    args.add("band", "A point within this radial distance (metres) of the "
        "design circle is on the lining and gets a Segment", a.options.band,
        defaults.band);
    args.add("bed_margin", "A point below the track bed's height plus this "
        "(metres) gets no Segment", a.options.bed_margin, defaults.bed_margin);
}

void TunnelRingFilter::initialize()
{
    TunnelRingArgs& a = *m_args;
    if (a.profilePath.empty())
        throwError("Option 'profile' (a circle profile TOML) is required.");
    a.options.plane = tunnelscan_abi::parsePlane(getName(), a.planeName);
    // Which library call builds the layout: a ring build log, or a regular
    // layout from its first station.
    const bool log = !a.ringsPath.empty();
    if (log == !std::isnan(a.firstStation))
        throwError("Give the ring layout: option 'ring_width' with "
            "'first_station' (and 'first_ring'), or option 'rings' (a ring "
            "build log CSV).");
    if (!log && std::isnan(a.ringWidth))
        throwError("Option 'first_station' needs option 'ring_width'.");

    a.alignment = tunnelscan_abi::readAlignment(getName(), a.piles,
        a.alignmentFile, a.alignmentName);
    tunnelscan_alignment* al = a.alignment.get();

    tunnelscan_profile* p = nullptr;
    tunnelscan_abi::check(tunnelscan_profile_from_toml(a.profilePath.c_str(),
        &p), getName(), "Option 'profile'");
    a.profile.reset(p);

    tunnelscan_ring_layout* l = nullptr;
    if (log)
        tunnelscan_abi::check(tunnelscan_ring_layout_from_csv(
                a.ringsPath.c_str(), a.ringWidth, a.jointsDeg.data(),
                a.jointsDeg.size(), &l),
            getName(), "Option 'rings'");
    else
    {
        // As `tunnelscan rings`: a regular layout runs to the alignment's end.
        double start = 0.0, end = 0.0;
        tunnelscan_abi::check(tunnelscan_alignment_range(al, &start, &end),
            getName());
        tunnelscan_abi::check(tunnelscan_ring_layout_new_regular(a.ringWidth,
                a.firstRing, a.firstStation, std::fmax(end, a.firstStation),
                a.jointsDeg.data(), a.jointsDeg.size(), &l),
            getName(), "Options 'ring_width'/'first_station'/'joints_deg'");
    }
    a.layout.reset(l);

    tunnelscan_ring_labeller* labeller = nullptr;
    tunnelscan_abi::check(tunnelscan_ring_labeller_new(al, p, l, &a.options,
        &labeller), getName());
    a.labeller.reset(labeller);
}

void TunnelRingFilter::addDimensions(PointLayoutPtr layout)
{
    m_args->ring = layout->registerOrAssignDim("Ring", Dimension::Type::Unsigned32);
    m_args->segment = layout->registerOrAssignDim("Segment",
        Dimension::Type::Unsigned32);
}

void TunnelRingFilter::label(size_t n)
{
    TunnelRingArgs& a = *m_args;
    a.rings.resize(n);
    a.segments.resize(n);
    size_t ringed = 0;
    const tunnelscan_status status = n == 1
        ? tunnelscan_ring_labeller_run_d(a.labeller.get(), a.xyz.data(), 1, 0,
              a.rings.data(), a.segments.data(), &ringed)
        : tunnelscan_rings_label_d(a.alignment.get(), a.profile.get(),
              a.layout.get(), &a.options, a.xyz.data(), n, 0, a.rings.data(),
              a.segments.data(), &ringed);
    tunnelscan_abi::check(status, getName());
    a.ringed += ringed;
    a.points += n;
}

void TunnelRingFilter::store(PointRef& point, size_t i)
{
    TunnelRingArgs& a = *m_args;
    point.setField(a.ring, a.rings[i]);
    point.setField(a.segment, a.segments[i]);
    if (a.segments[i] != TUNNELSCAN_LABEL_NONE)
        ++a.segmented;
}

void TunnelRingFilter::filter(PointView& view)
{
    TunnelRingArgs& a = *m_args;
    PointRef point = view.point(0);
    for (PointId begin = 0; begin < view.size(); begin += tunnelscan_abi::kBatch)
    {
        const size_t n = std::min<size_t>(tunnelscan_abi::kBatch, view.size() - begin);
        tunnelscan_abi::gatherXyz(view, begin, n, a.xyz);
        label(n);
        for (size_t i = 0; i < n; ++i)
        {
            point.setPointId(begin + i);
            store(point, i);
        }
    }
}

bool TunnelRingFilter::processOne(PointRef& point)
{
    TunnelRingArgs& a = *m_args;
    tunnelscan_abi::gatherXyz(point, a.xyz);
    label(1);
    store(point, 0);
    return true;
}

void TunnelRingFilter::done(PointTableRef)
{
    TunnelRingArgs& a = *m_args;
    size_t count = 0;
    tunnelscan_abi::check(tunnelscan_ring_layout_count(a.layout.get(), &count),
        getName());
    getMetadata().add("points", a.points);
    getMetadata().add("ringed", a.ringed);
    getMetadata().add("segmented", a.segmented);
    getMetadata().add("rings", static_cast<uint64_t>(count));
    getMetadata().add("none", static_cast<uint64_t>(TUNNELSCAN_LABEL_NONE));
}

} // namespace pdal
