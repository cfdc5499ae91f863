// Cuts the cross-section at one station out of a point cloud with
// tunnelscan::pcl::SectionFilter and prints the section's deviation summary.
//
//   section_filter_example [cloud.pcd [station [thickness]]]
//
// Without a file it makes a synthetic scan of a 100 m straight tunnel along +x
// (the paper's arch, a = 4 m about v = 1.56 m) with a 5 cm overbreak bulge in
// the vault between stations 45 and 55, and cuts it at station 50.
#include <tunnelscan/pcl/section_filter.hpp>

#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

int main(int argc, char **argv) {
  const double station = argc > 2 ? std::atof(argv[2]) : 50.0;
  const double thickness = argc > 3 ? std::atof(argv[3]) : 0.1;

  // The centreline and the design profile (owned here, borrowed by the filter).
  const double stations[3] = {0, 50, 100}, piles[9] = {0, 0, 0, 50, 0, 0, 100, 0, 0};
  tunnelscan_alignment *raw_alignment = nullptr;
  tunnelscan_profile *raw_profile = nullptr;
  if (tunnelscan_alignment_from_arrays(stations, piles, 3, &raw_alignment) != TUNNELSCAN_STATUS_OK ||
      tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &raw_profile) != TUNNELSCAN_STATUS_OK) {
    char msg[512];
    tunnelscan_last_error(msg, sizeof msg, nullptr);
    std::fprintf(stderr, "tunnelscan: %s\n", msg);
    return 1;
  }
  std::unique_ptr<tunnelscan_alignment, void (*)(tunnelscan_alignment *)> alignment(raw_alignment, tunnelscan_alignment_free);
  std::unique_ptr<tunnelscan_profile, void (*)(tunnelscan_profile *)> profile(raw_profile, tunnelscan_profile_free);

  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  if (argc > 1) {
    if (pcl::io::loadPCDFile(argv[1], *cloud) != 0) return 1;
  } else {
    const double a = 4.0, h = 1.56, pi = 3.14159265358979323846;
    for (double s = 0.0; s <= 100.0; s += 0.02) {
      for (int j = 0; j <= 180; j += 3) {
        const double th = j * pi / 180.0;
        const double bulge = (s > 45 && s < 55 && j > 60 && j < 120) ? 0.05 : 0.0;
        cloud->push_back(pcl::PointXYZ(float(s), float((a + bulge) * std::cos(th)), float(h + (a + bulge) * std::sin(th))));
      }
    }
  }

  tunnelscan::pcl::SectionFilter<pcl::PointXYZ> filter;
  filter.setInputCloud(cloud);
  filter.setAlignment(alignment.get());
  filter.setProfile(profile.get());
  filter.setStation(station);
  filter.setThickness(thickness);
  pcl::PointCloud<pcl::PointXYZ> section;
  try {
    filter.filter(section);
  } catch (const pcl::PCLException &e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }

  double sum = 0, sum2 = 0, out_max = -INFINITY, in_max = INFINITY;
  for (const auto &q : filter.getSectionPoints()) {
    sum += q.deviation;
    sum2 += q.deviation * q.deviation;
    out_max = std::fmax(out_max, q.deviation);
    in_max = std::fmin(in_max, q.deviation);
  }
  const double n = double(section.size());
  std::printf("station %.3f m, slab %.3f m: %zu of %zu points\n", station, thickness, section.size(), cloud->size());
  if (n > 0) {
    std::printf("deviation mean %+.4f m, rms %.4f m, max outward %+.4f m, max inward %+.4f m\n", sum / n,
                std::sqrt(sum2 / n), out_max, in_max);
  }
  return 0;
}
