// Shared glue of the tunnelscan PDAL stages: RAII owners for the C ABI's
// handles and the translation of a failed status into a stage error that names
// the option it came from. No geometry lives here; every computation is a call
// into libtunnelscan (include/tunnelscan.h).
#pragma once

#include <tunnelscan.h>

#include <pdal/PointRef.hpp>
#include <pdal/PointView.hpp>

#include <memory>
#include <string>
#include <vector>

namespace pdal
{
namespace tunnelscan_abi
{

// The message of the last failed tunnelscan call on this thread.
inline std::string lastError()
{
    char buf[1024];
    size_t n = 0;
    tunnelscan_last_error(buf, sizeof buf, &n);
    return std::string(buf);
}

struct AlignmentFree
{
    void operator()(tunnelscan_alignment* a) const { tunnelscan_alignment_free(a); }
};
struct ProfileFree
{
    void operator()(tunnelscan_profile* p) const { tunnelscan_profile_free(p); }
};
struct RegistrationFree
{
    void operator()(tunnelscan_registration* r) const { tunnelscan_registration_free(r); }
};

struct DeviatorFree
{
    void operator()(tunnelscan_deviator* d) const { tunnelscan_deviator_free(d); }
};
struct CutterFree
{
    void operator()(tunnelscan_cutter* c) const { tunnelscan_cutter_free(c); }
};
struct RingLayoutFree
{
    void operator()(tunnelscan_ring_layout* l) const { tunnelscan_ring_layout_free(l); }
};
struct RingLabellerFree
{
    void operator()(tunnelscan_ring_labeller* l) const { tunnelscan_ring_labeller_free(l); }
};

using Alignment = std::unique_ptr<tunnelscan_alignment, AlignmentFree>;
using Deviator = std::unique_ptr<tunnelscan_deviator, DeviatorFree>;
using Cutter = std::unique_ptr<tunnelscan_cutter, CutterFree>;
using Profile = std::unique_ptr<tunnelscan_profile, ProfileFree>;
using Registration = std::unique_ptr<tunnelscan_registration, RegistrationFree>;
using RingLayout = std::unique_ptr<tunnelscan_ring_layout, RingLayoutFree>;
using RingLabeller = std::unique_ptr<tunnelscan_ring_labeller, RingLabellerFree>;

// Parses the `plane` option: "normal" (the paper's plane, normal to the
// centreline tangent) or "vertical" (road practice). Returns false otherwise.
inline bool parsePlane(const std::string& s, uint32_t& out)
{
    if (s == "normal")
        out = TUNNELSCAN_PLANE_NORMAL;
    else if (s == "vertical")
        out = TUNNELSCAN_PLANE_VERTICAL;
    else
        return false;
    return true;
}

// Points per C ABI call in standard mode.
constexpr size_t kBatch = 65536;

// Packs X, Y, Z of points [begin, begin + n) of `view` into `xyz` (3n
// doubles, the packed layout of the C ABI's point arrays).
inline void gatherXyz(const PointView& view, PointId begin, size_t n,
    std::vector<double>& xyz)
{
    xyz.resize(3 * n);
    for (size_t i = 0; i < n; ++i)
    {
        xyz[3 * i] = view.getFieldAs<double>(Dimension::Id::X, begin + i);
        xyz[3 * i + 1] = view.getFieldAs<double>(Dimension::Id::Y, begin + i);
        xyz[3 * i + 2] = view.getFieldAs<double>(Dimension::Id::Z, begin + i);
    }
}

// Packs X, Y, Z of one point into `xyz` (3 doubles).
inline void gatherXyz(const PointRef& point, std::vector<double>& xyz)
{
    xyz.resize(3);
    xyz[0] = point.getFieldAs<double>(Dimension::Id::X);
    xyz[1] = point.getFieldAs<double>(Dimension::Id::Y);
    xyz[2] = point.getFieldAs<double>(Dimension::Id::Z);
}

} // namespace tunnelscan_abi
} // namespace pdal
