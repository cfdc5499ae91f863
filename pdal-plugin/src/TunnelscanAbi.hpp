// Shared glue of the tunnelscan PDAL stages: RAII owners for the C ABI's
// handles, the one check of a call's status (a failed call becomes a stage
// error with the library's whole message and the option it came from), and the
// parsing of the options every stage shares. No geometry, no defaults and no
// validation live here: every computation, default and rule is the library's
// (include/tunnelscan.h).
#pragma once

#include <tunnelscan.h>

#include <pdal/PointRef.hpp>
#include <pdal/PointView.hpp>
#include <pdal/pdal_types.hpp>

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

namespace pdal
{
namespace tunnelscan_abi
{

// A string the C ABI copies into a caller-owned buffer, read in full: `call(buf,
// len, &n)` is made once with no buffer to learn the length n, then with n + 1
// bytes (the protocol of tunnelscan_last_error and tunnelscan_registration_pair_id).
template <typename Call>
std::string readString(Call call)
{
    size_t n = 0;
    call(nullptr, 0, &n);
    std::string s(n + 1, '\0');
    call(&s[0], s.size(), &n);
    s.resize(std::min(n, s.size() - 1));
    return s;
}

// The message of the last failed tunnelscan call on this thread, in full.
inline std::string lastError()
{
    return readString([](char* buf, size_t len, size_t* n)
        { tunnelscan_last_error(buf, len, n); });
}

// Every call into libtunnelscan goes through this check: unless `status` is
// OK it throws the stage's error (as Stage::throwError words it, "<stage>:
// ") with `context` (the option the input came from, if any) and the
// library's message, which names the offending value.
inline void check(tunnelscan_status status, const std::string& stage,
    const std::string& context = std::string())
{
    if (status == TUNNELSCAN_STATUS_OK)
        return;
    throw pdal_error(stage + ": " + (context.empty() ? "" : context + ": ") +
        lastError());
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
// centreline tangent) or "vertical" (road practice), into a tunnelscan_plane.
inline uint32_t parsePlane(const std::string& stage, const std::string& s)
{
    if (s == "normal")
        return TUNNELSCAN_PLANE_NORMAL;
    if (s == "vertical")
        return TUNNELSCAN_PLANE_VERTICAL;
    throw pdal_error(stage + ": Option 'plane' must be 'normal' or "
        "'vertical', not '" + s + "'.");
}

// The `plane` option's word for a tunnelscan_plane (the inverse of parsePlane),
// to show the library's default plane as the option's default.
inline std::string planeName(uint32_t plane)
{
    return plane == TUNNELSCAN_PLANE_VERTICAL ? "vertical" : "normal";
}

// The centreline of the `piles` or `alignment` option (exactly one given; the
// library reads either file, recognising its format by content), with
// `alignment_name` choosing among several alignments.
inline Alignment readAlignment(const std::string& stage, const std::string& piles,
    const std::string& alignmentFile, const std::string& alignmentName)
{
    if (piles.empty() == alignmentFile.empty())
        throw pdal_error(stage + ": Give exactly one of option 'piles' (a CSV "
            "of station,x,y,z) or option 'alignment' (piles, LandXML or IFC).");
    const bool isPiles = !piles.empty();
    tunnelscan_alignment* a = nullptr;
    check(tunnelscan_alignment_from_file(isPiles ? piles.c_str() :
            alignmentFile.c_str(), alignmentName.empty() ? nullptr :
            alignmentName.c_str(), &a), stage,
        isPiles ? "Option 'piles'" : "Option 'alignment'");
    return Alignment(a);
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
