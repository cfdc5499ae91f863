// The C ABI from C++17: RAII ownership with std::unique_ptr, PCL-like float
// records with padding, std::vector buffers sized by the required-count
// protocol, and every export's error path returning a status (never throwing,
// never aborting). Closed forms as in tests/c/test_abi.c: a straight alignment
// along +x (station = x, u = y, v = z) and the paper's arch (a = 4, h = 1.56).
//
// usage: test_abi_cpp <scratch directory>
#include "tunnelscan.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

// Exported only by the test copy of the library (cargo feature debug-panic),
// so not declared in the installed header.
extern "C" tunnelscan_status tunnelscan_debug_force_panic(void);

namespace {

int failures = 0;

std::string last_error() {
  std::size_t n = 0;
  tunnelscan_last_error(nullptr, 0, &n);
  std::string s(n + 1, '\0');
  tunnelscan_last_error(s.data(), s.size(), &n);
  s.resize(n);
  return s;
}

void check(bool ok, const char *expr, int line) {
  if (!ok) {
    std::fprintf(stderr, "test_abi.cpp:%d: CHECK(%s) failed; last error: %s\n", line, expr, last_error().c_str());
    ++failures;
  }
}

#define CHECK(e) check((e), #e, __LINE__)
#define CHECK_OK(e) check((e) == TUNNELSCAN_STATUS_OK, #e, __LINE__)
#define CHECK_NEAR(a, b, tol) check(std::fabs(double(a) - double(b)) <= (tol), #a " ~ " #b, __LINE__)

template <class T, void (*Free)(T *)>
struct Deleter {
  void operator()(T *p) const { Free(p); }
};
using Alignment = std::unique_ptr<tunnelscan_alignment, Deleter<tunnelscan_alignment, tunnelscan_alignment_free>>;
using Profile = std::unique_ptr<tunnelscan_profile, Deleter<tunnelscan_profile, tunnelscan_profile_free>>;
using Model = std::unique_ptr<tunnelscan_model, Deleter<tunnelscan_model, tunnelscan_model_free>>;
using Registration = std::unique_ptr<tunnelscan_registration, Deleter<tunnelscan_registration, tunnelscan_registration_free>>;
using Slab = std::unique_ptr<tunnelscan_slab, Deleter<tunnelscan_slab, tunnelscan_slab_free>>;

// The layout of pcl::PointXYZ: three floats and a padding float.
struct PointXYZ {
  float x, y, z, pad;
};
static_assert(sizeof(PointXYZ) == 16, "PCL layout");

constexpr double kA = 4.0, kH = 1.56, kPi = 3.14159265358979323846;

std::array<double, 2> arch_point(double e, double deg) {
  const double th = deg * kPi / 180.0;
  return {(kA + e) * std::cos(th), kH + (kA + e) * std::sin(th)};
}

Alignment straight() {
  const std::array<double, 3> st{0, 50, 100};
  const std::array<double, 9> xyz{0, 0, 0, 50, 0, 0, 100, 0, 0};
  tunnelscan_alignment *a = nullptr;
  CHECK_OK(tunnelscan_alignment_from_arrays(st.data(), xyz.data(), st.size(), &a));
  return Alignment(a);
}

Profile arch() {
  tunnelscan_profile *p = nullptr;
  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &p));
  return Profile(p);
}

void test_files_and_model(const std::string &dir) {
  std::ofstream(dir + "/cpp-piles.csv") << "station,x,y,z\n0,0,0,0\n100,100,0,0\n";
  std::ofstream(dir + "/cpp-profile.toml") << "kind = \"straight-wall-arch\"\n";
  tunnelscan_alignment *ra = nullptr;
  tunnelscan_profile *rp = nullptr;
  CHECK_OK(tunnelscan_alignment_from_piles_csv((dir + "/cpp-piles.csv").c_str(), &ra));
  CHECK_OK(tunnelscan_profile_from_toml((dir + "/cpp-profile.toml").c_str(), &rp));
  Alignment a(ra);
  Profile p(rp);
  double s0 = 0, s1 = 0;
  CHECK_OK(tunnelscan_alignment_range(a.get(), &s0, &s1));
  CHECK(s0 == 0.0 && s1 == 100.0);
  tunnelscan_frame f{};
  CHECK_OK(tunnelscan_alignment_frame(a.get(), 42.0, TUNNELSCAN_PLANE_VERTICAL, &f));
  CHECK_NEAR(f.origin[0], 42.0, 1e-12);
  CHECK_NEAR(f.lateral[1], 1.0, 1e-12);

  tunnelscan_model *rm = nullptr;
  CHECK_OK(tunnelscan_model_sweep(a.get(), p.get(), 10.0, 1e-3, &rm));
  Model m(rm);
  tunnelscan_model_info info{};
  CHECK_OK(tunnelscan_model_info_get(m.get(), &info));
  CHECK(info.units == 10 && info.watertight == 1);
  const double *xyz = nullptr;
  const std::uint32_t *tri = nullptr;
  std::size_t nv = 0, nt = 0;
  CHECK_OK(tunnelscan_model_mesh(m.get(), &xyz, &nv, &tri, &nt));
  CHECK(nv == info.vertices && nt == info.triangles && xyz != nullptr && tri != nullptr);
  tunnelscan_unit u{};
  CHECK_OK(tunnelscan_model_unit(m.get(), 9, &u));
  CHECK_NEAR(u.end, 100.0, 1e-9);
  CHECK_OK(tunnelscan_model_write(m.get(), (dir + "/cpp-model.ply").c_str()));
  CHECK(std::ifstream(dir + "/cpp-model.ply").good());
  CHECK(tunnelscan_model_write(m.get(), (dir + "/no-such-dir/m.ply").c_str()) == TUNNELSCAN_STATUS_IO_ERROR);
  CHECK(tunnelscan_model_unit(m.get(), 10, &u) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
}

void test_points() {
  Alignment a = straight();
  Profile p = arch();
  // A PCL-like cloud: a ring of points 0.1 outside the vault at station 25.
  std::vector<PointXYZ> cloud;
  for (int deg = 10; deg <= 170; deg += 20) {
    auto uv = arch_point(0.1, deg);
    cloud.push_back({25.0f, float(uv[0]), float(uv[1]), 0.0f});
  }
  std::vector<tunnelscan_location> loc(cloud.size());
  std::size_t located = 0;
  CHECK_OK(tunnelscan_alignment_locate_f(a.get(), &cloud[0].x, cloud.size(), sizeof(PointXYZ), TUNNELSCAN_PLANE_NORMAL,
                                         loc.data(), &located));
  CHECK(located == cloud.size());
  for (const auto &l : loc) CHECK_NEAR(l.station, 25.0, 1e-6);

  std::vector<tunnelscan_point_deviation> dev(cloud.size());
  std::size_t flagged = 1;
  CHECK_OK(tunnelscan_deviation_f(a.get(), p.get(), &cloud[0].x, cloud.size(), sizeof(PointXYZ), TUNNELSCAN_PLANE_NORMAL,
                                  INFINITY, dev.data(), &flagged));
  CHECK(flagged == 0);
  for (const auto &d : dev) CHECK_NEAR(d.deviation, 0.1, 1e-5);

  std::vector<std::array<double, 3>> dcloud;
  for (const auto &q : cloud) dcloud.push_back({double(q.x), double(q.y), double(q.z)});
  CHECK_OK(tunnelscan_alignment_locate_d(a.get(), dcloud[0].data(), dcloud.size(), 0, TUNNELSCAN_PLANE_NORMAL, loc.data(),
                                         nullptr));
  CHECK_OK(tunnelscan_deviation_d(a.get(), p.get(), dcloud[0].data(), dcloud.size(), 0, TUNNELSCAN_PLANE_NORMAL, INFINITY,
                                  dev.data(), nullptr));
  for (std::size_t i = 0; i < dev.size(); ++i) {
    std::array<double, 2> uv{dcloud[i][1], dcloud[i][2]};
    double d = 0;
    CHECK_OK(tunnelscan_profile_deviation(p.get(), 25.0, uv.data(), 1, 0, &d));
    CHECK_NEAR(dev[i].deviation, d, 1e-12);
  }

  // The required-count protocol: ask, size the vectors, ask again.
  tunnelscan_slab_params params{25.0, 0.5, 50.0, TUNNELSCAN_PLANE_NORMAL};
  std::size_t n = 0;
  CHECK(tunnelscan_slab_extract_f(a.get(), p.get(), &params, &cloud[0].x, cloud.size(), sizeof(PointXYZ), nullptr, nullptr,
                                  0, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(n == cloud.size());
  std::vector<std::size_t> idx(n);
  std::vector<tunnelscan_section_point> sp(n);
  CHECK_OK(tunnelscan_slab_extract_f(a.get(), p.get(), &params, &cloud[0].x, cloud.size(), sizeof(PointXYZ), idx.data(),
                                     sp.data(), n, &n));
  for (const auto &s : sp) CHECK_NEAR(s.deviation, 0.1, 1e-5);
  CHECK_OK(tunnelscan_slab_extract_d(a.get(), p.get(), &params, dcloud[0].data(), dcloud.size(), 0, idx.data(), sp.data(), n,
                                     &n));
  CHECK(n == cloud.size());

  tunnelscan_slab *rs = nullptr;
  params.station = 25.2;
  params.thickness = 0.3;  // |w| = 0.2 > 0.15: nothing
  CHECK_OK(tunnelscan_slab_new_f(a.get(), p.get(), &params, &cloud[0].x, cloud.size(), sizeof(PointXYZ), &rs));
  Slab empty(rs);
  const std::size_t *si = nullptr;
  const tunnelscan_section_point *spp = nullptr;
  CHECK_OK(tunnelscan_slab_get(empty.get(), &si, &spp, &n));
  CHECK(n == 0);
  params.thickness = 0.5;
  CHECK_OK(tunnelscan_slab_new_d(a.get(), nullptr, &params, dcloud[0].data(), dcloud.size(), 0, &rs));
  Slab full(rs);
  CHECK_OK(tunnelscan_slab_get(full.get(), &si, &spp, &n));
  CHECK(n == cloud.size() && si[n - 1] == n - 1 && std::isnan(spp[0].deviation));
  CHECK_NEAR(spp[0].w, -0.2, 1e-5);
}

void test_registration() {
  // bim = Rz(90°) scan + (10, -5, 1), as PCL clouds (floats, stride 16).
  std::vector<PointXYZ> scan{{0, 0, 0, 0}, {10, 0, 0, 0}, {5, 4, 6, 0}, {2, -4, 3, 0}, {7, 3, -1, 0}};
  std::vector<PointXYZ> bim;
  for (const auto &s : scan) bim.push_back({-s.y + 10.0f, s.x - 5.0f, s.z + 1.0f, 0.0f});
  tunnelscan_registration *rr = nullptr;
  CHECK_OK(tunnelscan_register_f(&scan[0].x, sizeof(PointXYZ), &bim[0].x, sizeof(PointXYZ), nullptr, scan.size(), 0, &rr));
  Registration r(rr);
  std::array<double, 16> m{};
  CHECK_OK(tunnelscan_registration_matrix(r.get(), m.data()));
  const std::array<double, 16> expect{0, -1, 0, 10, 1, 0, 0, -5, 0, 0, 1, 1, 0, 0, 0, 1};
  for (int i = 0; i < 16; ++i) CHECK_NEAR(m[i], expect[i], 1e-6);
  tunnelscan_registration_info info{};
  CHECK_OK(tunnelscan_registration_info_get(r.get(), &info));
  CHECK(info.pairs == 5 && info.dof == 9 && info.rms < 1e-5);
  std::size_t n = 0;
  CHECK(tunnelscan_registration_residuals(r.get(), nullptr, 0, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL && n == 5);
  std::vector<double> res(n);
  CHECK_OK(tunnelscan_registration_residuals(r.get(), res.data(), res.size(), &n));
  CHECK_OK(tunnelscan_registration_rejected(r.get(), nullptr, 0, &n));
  CHECK(n == 0);

  std::vector<PointXYZ> moved = scan;
  CHECK_OK(tunnelscan_registration_apply_f(r.get(), &moved[0].x, moved.size(), sizeof(PointXYZ)));
  for (std::size_t i = 0; i < moved.size(); ++i) CHECK_NEAR(moved[i].x, bim[i].x, 1e-5);
  std::vector<std::array<double, 3>> d{{1, 2, 3}};
  CHECK_OK(tunnelscan_registration_apply_d(r.get(), d[0].data(), 1, 0));
  CHECK_NEAR(d[0][0], 8.0, 1e-6);

  std::vector<std::array<double, 3>> ds, db;
  for (std::size_t i = 0; i < scan.size(); ++i) {
    ds.push_back({scan[i].x, scan[i].y, scan[i].z});
    db.push_back({bim[i].x, bim[i].y, bim[i].z});
  }
  db[4][0] += 2.0;  // a blunder
  CHECK_OK(tunnelscan_register_d(ds[0].data(), 0, db[0].data(), 0, nullptr, ds.size(), TUNNELSCAN_REGISTER_ROBUST, &rr));
  Registration robust(rr);
  std::array<std::size_t, 5> ids{};
  CHECK_OK(tunnelscan_registration_rejected(robust.get(), ids.data(), ids.size(), &n));
  CHECK(n == 1 && ids[0] == 4);
}

void test_errors() {
  CHECK(tunnelscan_debug_force_panic() == TUNNELSCAN_STATUS_PANIC);
  CHECK(last_error().find("forced") != std::string::npos);
  CHECK(std::string(tunnelscan_version()) == TUNNELSCAN_VERSION_STRING);
  tunnelscan_alignment *a = nullptr;
  CHECK(tunnelscan_alignment_from_piles_csv("/nonexistent/piles.csv", &a) == TUNNELSCAN_STATUS_IO_ERROR);
  CHECK(last_error().find("/nonexistent/piles.csv") != std::string::npos);
  CHECK(a == nullptr);
  tunnelscan_registration *r = nullptr;
  std::vector<PointXYZ> three{{0, 0, 0, 0}, {1, 0, 0, 0}, {2, 0, 0, 0}};
  CHECK(tunnelscan_register_f(&three[0].x, 16, &three[0].x, 16, nullptr, 3, 0, &r) == TUNNELSCAN_STATUS_DEGENERATE);
  CHECK(tunnelscan_register_f(&three[0].x, 6, &three[0].x, 16, nullptr, 3, 0, &r) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(r == nullptr);
  // Errors are per thread, and a later success does not clear the message.
  Alignment ok = straight();
  CHECK(last_error().find("stride 6") != std::string::npos);
}

}  // namespace

int main(int argc, char **argv) {
  const std::string dir = argc > 1 ? argv[1] : ".";
  test_files_and_model(dir);
  test_points();
  test_registration();
  test_errors();
  if (failures != 0) {
    std::fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  std::printf("test_abi_cpp: all checks passed\n");
  return 0;
}
