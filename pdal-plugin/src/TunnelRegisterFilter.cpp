#include "TunnelRegisterFilter.hpp"
#include "TunnelscanAbi.hpp"

#include <pdal/PointView.hpp>
#include <pdal/util/ProgramArgs.hpp>

#include <algorithm>
#include <iomanip>
#include <sstream>
#include <vector>

namespace pdal
{

static StaticPluginInfo const s_info
{
    "filters.tunnelregister",
    "Registers the scan onto the BIM model: the rigid (optionally scaled) "
    "transform from control pairs by SVD, applied to every point (tunnelscan)",
    "https://github.com/tunnelscan/tunnelscan#pdal-plugin"
};

CREATE_SHARED_STAGE(TunnelRegisterFilter, s_info)

namespace
{
std::string pairId(const tunnelscan_registration* r, size_t i)
{
    return tunnelscan_abi::readString([r, i](char* buf, size_t len, size_t* n)
        { tunnelscan_registration_pair_id(r, i, buf, len, n); });
}
}

struct TunnelRegisterArgs
{
    std::string pairs;
    std::string pairsText;
    bool robust = false;
    bool scale = false;
    tunnelscan_abi::Registration registration;
    std::vector<double> xyz;
};

TunnelRegisterFilter::TunnelRegisterFilter() : m_args(new TunnelRegisterArgs)
{}

TunnelRegisterFilter::~TunnelRegisterFilter()
{}

std::string TunnelRegisterFilter::getName() const
{
    return s_info.name;
}

void TunnelRegisterFilter::addArgs(ProgramArgs& args)
{
    args.add("pairs", "Control pairs CSV file with header "
        "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z[,weight] (scan = this point "
        "cloud, BIM = the model's frame)", m_args->pairs).setOptionalPositional();
    args.add("pairs_text", "The control pairs CSV itself instead of a 'pairs' "
        "file: header and rows as in the file, rows separated by ';' or "
        "newlines", m_args->pairsText);
    args.add("robust", "Reject gross outliers (mis-picked features) by "
        "consensus before the fit; rejected ids go to metadata", m_args->robust,
        false);
    args.add("scale", "Also estimate a uniform scale (Umeyama); off = rigid",
        m_args->scale, false);
}

void TunnelRegisterFilter::initialize()
{
    TunnelRegisterArgs& a = *m_args;
    if (a.pairs.empty() == a.pairsText.empty())
        throwError("Give exactly one of option 'pairs' (a CSV file of control "
            "pairs) or option 'pairs_text' (the CSV inline).");
    const uint32_t flags = (a.scale ? TUNNELSCAN_REGISTER_SCALE : 0u) |
        (a.robust ? TUNNELSCAN_REGISTER_ROBUST : 0u);
    tunnelscan_registration* r = nullptr;
    if (!a.pairs.empty())
        tunnelscan_abi::check(tunnelscan_register_csv(a.pairs.c_str(), flags,
            &r), getName(), "Option 'pairs'");
    else
    {
        std::string text = a.pairsText;
        std::replace(text.begin(), text.end(), ';', '\n');
        tunnelscan_abi::check(tunnelscan_register_csv_text(text.c_str(), flags,
            &r), getName(), "Option 'pairs_text'");
    }
    a.registration.reset(r);
}

void TunnelRegisterFilter::ready(PointTableRef)
{
    const tunnelscan_registration* r = m_args->registration.get();
    double m[16];
    tunnelscan_registration_info info{};
    tunnelscan_abi::check(tunnelscan_registration_matrix(r, m), getName());
    tunnelscan_abi::check(tunnelscan_registration_info_get(r, &info), getName());

    // The matrix as filters.transformation's `matrix` option takes it:
    // 16 numbers, row-major, round-trip precision.
    std::ostringstream matrix;
    matrix << std::setprecision(17);
    for (int i = 0; i < 16; ++i)
        matrix << (i ? " " : "") << m[i];
    MetadataNode meta = getMetadata();
    meta.add("matrix", matrix.str(), "scan→BIM transform, 4×4 row-major");
    meta.add("rms", info.rms, "RMS residual of the pairs used, metres");
    meta.add("max_residual", info.max_residual, "largest residual, metres");
    meta.add("sigma0", info.sigma0, "a-posteriori sigma of unit weight, metres");
    meta.add("det", info.det);
    meta.add("scale", info.scale);
    meta.add("pairs", static_cast<uint64_t>(info.pairs));
    meta.add("weak_roll", info.weak_roll != 0);

    std::vector<double> norms(info.pairs);
    size_t n = 0;
    tunnelscan_abi::check(tunnelscan_registration_residuals(r, norms.data(),
        norms.size(), &n), getName());
    for (size_t i = 0; i < n; ++i)
    {
        MetadataNode p = meta.addList("residuals");
        p.add("id", pairId(r, i));
        p.add("norm", norms[i]);
    }
    std::vector<size_t> rejected(info.pairs);
    tunnelscan_abi::check(tunnelscan_registration_rejected(r, rejected.data(),
        rejected.size(), &n), getName());
    for (size_t i = 0; i < n; ++i)
        meta.addList("rejected", pairId(r, rejected[i]));
}

void TunnelRegisterFilter::filter(PointView& view)
{
    TunnelRegisterArgs& a = *m_args;
    for (PointId begin = 0; begin < view.size(); begin += tunnelscan_abi::kBatch)
    {
        const size_t n = std::min<size_t>(tunnelscan_abi::kBatch, view.size() - begin);
        tunnelscan_abi::gatherXyz(view, begin, n, a.xyz);
        tunnelscan_abi::check(tunnelscan_registration_apply_d(
            a.registration.get(), a.xyz.data(), n, 0), getName());
        for (size_t i = 0; i < n; ++i)
        {
            view.setField(Dimension::Id::X, begin + i, a.xyz[3 * i]);
            view.setField(Dimension::Id::Y, begin + i, a.xyz[3 * i + 1]);
            view.setField(Dimension::Id::Z, begin + i, a.xyz[3 * i + 2]);
        }
    }
    view.invalidateProducts();
}

bool TunnelRegisterFilter::processOne(PointRef& point)
{
    double p[3] = {point.getFieldAs<double>(Dimension::Id::X),
        point.getFieldAs<double>(Dimension::Id::Y),
        point.getFieldAs<double>(Dimension::Id::Z)};
    tunnelscan_abi::check(tunnelscan_registration_apply_d(
        m_args->registration.get(), p, 1, 0), getName());
    point.setField(Dimension::Id::X, p[0]);
    point.setField(Dimension::Id::Y, p[1]);
    point.setField(Dimension::Id::Z, p[2]);
    return true;
}

} // namespace pdal
