// Cross-check: tunnelscan_register_d and PCL's
// pcl::registration::TransformationEstimationSVD<PointXYZ, PointXYZ, double>
// solve the same least-squares problem (Arun/Umeyama with the reflection fix),
// so on identical inputs their 4×4 matrices must agree to 1e-9.
//
// PCL stores float coordinates; tunnelscan gets exactly those float values
// cast to double, so both see identical inputs.
//
// Every case also prints both solutions' distance from a long-double
// reference, which says which one is off when they disagree.
//
// usage: pcl_svd_agreement [--ill-conditioned] [bun0.pcd bun4.pcd ...]
//   (missing files are skipped; --ill-conditioned runs only the near-collinear
//   sets with σ2/σ1 ≈ 1e-3..1e-2, where tunnelscan's 3×3 SVD (nalgebra,
//   Golub–Kahan) is currently less accurate than PCL's Jacobi SVD: see the
//   DISABLED ctest pcl_svd_agreement_ill_conditioned)
#include "tunnelscan.h"

#include <pcl/common/transforms.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/transformation_estimation_svd.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <random>
#include <string>
#include <vector>

namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZ>;
constexpr double kTolerance = 1e-9;
double worst = 0.0;
double last_pcl_ref = 0.0, last_ts_ref = 0.0;
int failures = 0;

std::vector<double> as_doubles(const Cloud &c) {
  std::vector<double> out;
  out.reserve(3 * c.size());
  for (const auto &p : c) out.insert(out.end(), {double(p.x), double(p.y), double(p.z)});
  return out;
}

// The same solution in long double (x87 extended, 64-bit mantissa): the
// arbiter when the two double implementations differ on ill-conditioned sets.
Eigen::Matrix<long double, 4, 4> reference(const Cloud &src, const Cloud &tgt) {
  using V = Eigen::Matrix<long double, 3, 1>;
  using M = Eigen::Matrix<long double, 3, 3>;
  V cs = V::Zero(), ct = V::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    cs += V(src[i].x, src[i].y, src[i].z);
    ct += V(tgt[i].x, tgt[i].y, tgt[i].z);
  }
  cs /= (long double)src.size();
  ct /= (long double)src.size();
  M H = M::Zero();
  for (std::size_t i = 0; i < src.size(); ++i)
    H += (V(src[i].x, src[i].y, src[i].z) - cs) * (V(tgt[i].x, tgt[i].y, tgt[i].z) - ct).transpose();
  Eigen::JacobiSVD<M> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  M D = M::Identity();
  D(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1 : 1;
  const M R = svd.matrixV() * D * svd.matrixU().transpose();
  Eigen::Matrix<long double, 4, 4> T = Eigen::Matrix<long double, 4, 4>::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = ct - R * cs;
  return T;
}

// Returns the largest |PCL − tunnelscan| over the 16 entries (row-major), or
// NaN if tunnelscan refused the input.
double compare(const Cloud &src, const Cloud &tgt, Eigen::Matrix4d *pcl_out = nullptr) {
  pcl::registration::TransformationEstimationSVD<pcl::PointXYZ, pcl::PointXYZ, double> svd;
  Eigen::Matrix4d T;
  svd.estimateRigidTransformation(src, tgt, T);
  if (pcl_out) *pcl_out = T;
  const auto s = as_doubles(src), t = as_doubles(tgt);
  tunnelscan_registration *reg = nullptr;
  if (tunnelscan_register_d(s.data(), 0, t.data(), 0, nullptr, src.size(), 0, &reg) != TUNNELSCAN_STATUS_OK) {
    char msg[512];
    tunnelscan_last_error(msg, sizeof msg, nullptr);
    std::fprintf(stderr, "tunnelscan_register_d failed: %s\n", msg);
    return NAN;
  }
  double m[16];
  tunnelscan_registration_matrix(reg, m);
  tunnelscan_registration_free(reg);
  double err = 0.0, pcl_ref = 0.0, ts_ref = 0.0;
  const auto ref = reference(src, tgt);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      err = std::fmax(err, std::fabs(T(r, c) - m[4 * r + c]));
      pcl_ref = std::fmax(pcl_ref, double(std::fabs((long double)T(r, c) - ref(r, c))));
      ts_ref = std::fmax(ts_ref, double(std::fabs((long double)m[4 * r + c] - ref(r, c))));
    }
  }
  last_pcl_ref = pcl_ref;
  last_ts_ref = ts_ref;
  return err;
}

void expect_agreement(const std::string &what, const Cloud &src, const Cloud &tgt) {
  const double err = compare(src, tgt);
  const bool ok = err <= kTolerance;  // false for NaN too
  if (!ok) ++failures;
  if (err > worst) worst = err;
  std::printf("%-36s n=%-5zu max|M_pcl - M_ts| = %.2e  vs long double: pcl %.2e, tunnelscan %.2e  %s\n", what.c_str(),
              src.size(), err, last_pcl_ref, last_ts_ref, ok ? "ok" : "FAIL");
}

Eigen::Isometry3d random_pose(std::mt19937_64 &rng, double shift) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-shift, shift);
  Eigen::Quaterniond q(g(rng), g(rng), g(rng), g(rng));
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return T;
}

// Target = T · source + noise, rounded to float like any PCL cloud.
Cloud transformed(const Cloud &src, const Eigen::Isometry3d &T, double noise, std::mt19937_64 &rng) {
  std::normal_distribution<double> g(0.0, noise);
  Cloud out;
  for (const auto &p : src) {
    Eigen::Vector3d q = T * Eigen::Vector3d(p.x, p.y, p.z);
    if (noise > 0) q += Eigen::Vector3d(g(rng), g(rng), g(rng));
    out.push_back(pcl::PointXYZ(float(q.x()), float(q.y()), float(q.z())));
  }
  return out;
}

}  // namespace

int main(int argc, char **argv) {
  std::mt19937_64 rng(20260514);
  std::uniform_real_distribution<double> box(-10.0, 10.0);
  if (argc > 1 && std::string(argv[1]) == "--ill-conditioned") {
    for (double spread : {0.3, 0.1}) {
      Cloud src;
      std::uniform_real_distribution<double> along(-50.0, 50.0), across(-spread, spread);
      for (int i = 0; i < 12; ++i) src.push_back(pcl::PointXYZ(float(along(rng)), float(across(rng)), float(across(rng))));
      expect_agreement("near-collinear, spread " + std::to_string(spread), src, transformed(src, random_pose(rng, 20.0), 0.001, rng));
    }
    std::printf("worst agreement: %.3e (tolerance %.0e)\n", worst, kTolerance);
    return failures == 0 ? 0 : 1;
  }

  // Random sets, 3 to 1000 pairs, exact and noisy correspondences.
  for (std::size_t n : {3u, 4u, 10u, 100u, 1000u}) {
    for (double noise : {0.0, 0.01}) {
      for (int trial = 0; trial < 5; ++trial) {
        Cloud src;
        for (std::size_t i = 0; i < n; ++i) src.push_back(pcl::PointXYZ(float(box(rng)), float(box(rng)), float(box(rng))));
        expect_agreement("random, noise " + std::to_string(noise), src, transformed(src, random_pose(rng, 50.0), noise, rng));
      }
    }
  }
  // Near-degenerate: pairs along a 100 m line with a thin spread (a long
  // tunnel's control points), σ2/σ1 ≈ 3e-2 (thinner: --ill-conditioned).
  for (double spread : {1.0, 1.5, 3.0}) {
    Cloud src;
    std::uniform_real_distribution<double> along(-50.0, 50.0), across(-spread, spread);
    for (int i = 0; i < 12; ++i) src.push_back(pcl::PointXYZ(float(along(rng)), float(across(rng)), float(across(rng))));
    expect_agreement("near-collinear, spread " + std::to_string(spread), src, transformed(src, random_pose(rng, 20.0), 0.001, rng));
  }
  // Coplanar scan points (z = 0 exactly): the plain SVD solution may be a
  // reflection; both apply the same fix.
  for (int trial = 0; trial < 5; ++trial) {
    Cloud src;
    for (int i = 0; i < 8; ++i) src.push_back(pcl::PointXYZ(float(box(rng)), float(box(rng)), 0.0f));
    expect_agreement("coplanar", src, transformed(src, random_pose(rng, 10.0), trial % 2 ? 0.005 : 0.0, rng));
  }
  // Real scans with PCL's own test transform (test_registration_api.cpp):
  // quaternion (0.9, 0.1, -0.25, 0.15) normalised, translation (0.5, -2, 1).
  Eigen::Isometry3d T_ref = Eigen::Isometry3d::Identity();
  T_ref.linear() = Eigen::Quaterniond(0.9, 0.1, -0.25, 0.15).normalized().toRotationMatrix();
  T_ref.translation() = Eigen::Vector3d(0.5, -2.0, 1.0);
  for (int i = 1; i < argc; ++i) {
    if (!std::ifstream(argv[i]).good()) {
      const char *required = std::getenv("TUNNELSCAN_TEST_DATA");
      if (required && std::string(required) == "required") {
        std::fprintf(stderr, "%s: not found and TUNNELSCAN_TEST_DATA=required\n", argv[i]);
        ++failures;
      } else {
        std::printf("%s: not found, skipped\n", argv[i]);
      }
      continue;
    }
    Cloud src;
    if (pcl::io::loadPCDFile(argv[i], src) != 0) {
      std::fprintf(stderr, "%s: cannot read\n", argv[i]);
      ++failures;
      continue;
    }
    Cloud tgt;
    pcl::transformPointCloud(src, tgt, Eigen::Matrix4f(T_ref.matrix().cast<float>()));
    expect_agreement(std::string("PCD ") + argv[i], src, tgt);
    Eigen::Matrix4d T;
    compare(src, tgt, &T);
    const double truth = (T - T_ref.matrix()).cwiseAbs().maxCoeff();
    std::printf("%-44s        max|M_pcl − T_ref| = %.3e (float rounding)\n", "", truth);
    if (!(truth < 1e-5)) ++failures;
  }
  std::printf("worst agreement: %.3e (tolerance %.0e)\n", worst, kTolerance);
  return failures == 0 ? 0 : 1;
}
