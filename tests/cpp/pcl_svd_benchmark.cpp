// Timing comparison (a benchmark, not a test): PCL's
// TransformationEstimationSVD<PointXYZ, PointXYZ, double> against
// tunnelscan_register_d (which also computes residuals, σ0 and the
// conditioning report, read back here with tunnelscan_registration_info_get)
// on 9, 1000, 100000 and 1000000 pairs.
//
// usage: pcl_svd_benchmark        (build with optimisation: CMAKE_BUILD_TYPE=Release)
#include "tunnelscan.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/transformation_estimation_svd.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

template <class F>
double median_microseconds(int reps, F &&f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto a = Clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::micro>(Clock::now() - a).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

}  // namespace

int main() {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> box(-50.0, 50.0);
  std::normal_distribution<double> noise(0.0, 0.005);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(0.9, 0.1, -0.25, 0.15).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.5, -2.0, 1.0);
  std::printf("%8s %16s %22s %8s\n", "pairs", "PCL SVD (µs)", "tunnelscan_register (µs)", "ratio");
  for (std::size_t n : {9u, 1000u, 100000u, 1000000u}) {
    pcl::PointCloud<pcl::PointXYZ> src, tgt;
    std::vector<double> s, t;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d p(box(rng), box(rng), box(rng));
      const Eigen::Vector3d q = T * p + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      src.push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
      tgt.push_back(pcl::PointXYZ(float(q.x()), float(q.y()), float(q.z())));
      s.insert(s.end(), {double(src.back().x), double(src.back().y), double(src.back().z)});
      t.insert(t.end(), {double(tgt.back().x), double(tgt.back().y), double(tgt.back().z)});
    }
    const int reps = n <= 1000 ? 2001 : n <= 100000 ? 21 : 7;
    pcl::registration::TransformationEstimationSVD<pcl::PointXYZ, pcl::PointXYZ, double> svd;
    Eigen::Matrix4d M;
    double sink = 0.0;
    const double pcl_us = median_microseconds(reps, [&] { svd.estimateRigidTransformation(src, tgt, M); });
    const double ts_us = median_microseconds(reps, [&] {
      tunnelscan_registration *r = nullptr;
      if (tunnelscan_register_d(s.data(), 0, t.data(), 0, nullptr, n, 0, &r) == TUNNELSCAN_STATUS_OK) {
        tunnelscan_registration_info info;
        tunnelscan_registration_info_get(r, &info);
        sink += info.sigma0;
        tunnelscan_registration_free(r);
      }
    });
    std::printf("%8zu %16.2f %22.2f %8.2f\n", n, pcl_us, ts_us, ts_us / pcl_us);
    if (!(sink >= 0.0)) std::printf("(σ0 was not finite)\n");
  }
  return 0;
}
