// tunnelscan::pcl::SectionFilter on a synthetic cloud with closed-form
// answers. Straight alignment along +x (station = x, u = y, v = z); the
// paper's arch (intrados radius a = 4 about (0, h = 1.56)). Rings of points
// every 0.25 m of station, each ring 0.1 m outside the vault (deviation +0.1)
// plus one wall point 0.05 m inside (deviation −0.05) and one "mountain"
// point 60 m away (beyond the 50 m extent).
#include <tunnelscan/pcl/section_filter.hpp>

#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace {

int failures = 0;
#define CHECK(e)                                                   \
  do {                                                             \
    if (!(e)) {                                                    \
      std::fprintf(stderr, "%s:%d: CHECK(%s)\n", __FILE__, __LINE__, #e); \
      ++failures;                                                  \
    }                                                              \
  } while (0)
#define CHECK_NEAR(a, b, tol) CHECK(std::fabs(double(a) - double(b)) <= (tol))

constexpr double kA = 4.0, kH = 1.56, kPi = 3.14159265358979323846;
constexpr int kVault = 9;  // vault points per ring, 10°..170°

template <class PointT>
typename pcl::PointCloud<PointT>::Ptr tunnel_cloud() {
  typename pcl::PointCloud<PointT>::Ptr cloud(new pcl::PointCloud<PointT>);
  for (int k = 0; k <= 400; ++k) {  // stations 0, 0.25, …, 100
    const float s = float(0.25 * k);
    for (int j = 0; j < kVault; ++j) {
      const double th = (10.0 + 20.0 * j) * kPi / 180.0;
      PointT p;
      p.x = s;
      p.y = float((kA + 0.1) * std::cos(th));
      p.z = float(kH + (kA + 0.1) * std::sin(th));
      cloud->push_back(p);
    }
    PointT wall;
    wall.x = s, wall.y = float(-(kA - 0.05)), wall.z = 1.0f;
    cloud->push_back(wall);
    PointT mountain;
    mountain.x = s, mountain.y = 60.0f, mountain.z = 30.0f;
    cloud->push_back(mountain);
  }
  return cloud;
}

struct Handles {
  tunnelscan_alignment *alignment = nullptr;
  tunnelscan_profile *profile = nullptr;
  Handles() {
    const double st[3] = {0, 50, 100}, xyz[9] = {0, 0, 0, 50, 0, 0, 100, 0, 0};
    CHECK(tunnelscan_alignment_from_arrays(st, xyz, 3, &alignment) == TUNNELSCAN_STATUS_OK);
    CHECK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &profile) == TUNNELSCAN_STATUS_OK);
  }
  ~Handles() {
    tunnelscan_profile_free(profile);
    tunnelscan_alignment_free(alignment);
  }
};

template <class PointT>
void slab_holds_one_ring_with_closed_form_deviations(const Handles &h) {
  auto cloud = tunnel_cloud<PointT>();
  tunnelscan::pcl::SectionFilter<PointT> f(true);
  f.setInputCloud(cloud);
  f.setAlignment(h.alignment);
  f.setProfile(h.profile);
  f.setStation(40.0);
  f.setThickness(0.3);  // |w| ≤ 0.15: only the ring at 40.0 (the next ones are 0.25 away)
  pcl::PointCloud<PointT> out;
  f.filter(out);
  CHECK(out.size() == kVault + 1);  // the mountain point is beyond the extent
  CHECK(out.width == out.size() && out.height == 1);
  CHECK(f.getSectionPoints().size() == out.size());
  CHECK(f.getRemovedIndices()->size() == cloud->size() - out.size());
  const std::size_t ring = 160 * (kVault + 2);  // first index of station 40
  for (std::size_t k = 0; k < out.size(); ++k) {
    const auto &q = f.getSectionPoints()[k];
    CHECK(f.getKeptIndices()[k] == int(ring + k));
    CHECK(out[k].x == 40.0f);
    CHECK_NEAR(q.station, 40.0, 0);
    CHECK_NEAR(q.u, out[k].y, 1e-6);
    CHECK_NEAR(q.v, out[k].z, 1e-6);
    CHECK_NEAR(q.w, 0.0, 1e-9);
    CHECK_NEAR(q.deviation, k < kVault ? 0.1 : -0.05, 1e-5);
  }
  // A wider extent picks up the mountain point; its deviation is large and positive.
  f.setExtent(100.0);
  f.filter(out);
  CHECK(out.size() == kVault + 2);
  CHECK(f.getSectionPoints().back().deviation > 50.0);
}

void indices_and_planes(const Handles &h) {
  auto cloud = tunnel_cloud<pcl::PointXYZ>();
  // Only the wall points (every 11th from index 9).
  pcl::IndicesPtr walls(new pcl::Indices);
  for (std::size_t i = kVault; i < cloud->size(); i += kVault + 2) walls->push_back(int(i));
  tunnelscan::pcl::SectionFilter<pcl::PointXYZ> f;
  f.setInputCloud(cloud);
  f.setIndices(walls);
  f.setAlignment(h.alignment);
  f.setProfile(nullptr);
  f.setPlane(tunnelscan::pcl::Plane::Vertical);
  f.setStation(10.0);
  f.setThickness(0.6);  // rings at 9.75, 10, 10.25
  pcl::PointCloud<pcl::PointXYZ> out;
  f.filter(out);
  CHECK(out.size() == 3);
  CHECK(f.getKeptIndices().size() == 3 && f.getKeptIndices()[1] == int(40 * (kVault + 2) + kVault));
  CHECK_NEAR(f.getSectionPoints()[0].w, -0.25, 1e-6);
  CHECK(std::isnan(f.getSectionPoints()[0].deviation));
}

void errors_throw(const Handles &h) {
  auto cloud = tunnel_cloud<pcl::PointXYZ>();
  tunnelscan::pcl::SectionFilter<pcl::PointXYZ> f;
  f.setInputCloud(cloud);
  pcl::PointCloud<pcl::PointXYZ> out;
  bool threw = false;
  try {
    f.filter(out);
  } catch (const pcl::PCLException &) {
    threw = true;
  }
  CHECK(threw);
  f.setAlignment(h.alignment);
  f.setStation(120.0);
  threw = false;
  try {
    f.filter(out);
  } catch (const pcl::PCLException &e) {
    threw = std::string(e.what()).find("120") != std::string::npos;
  }
  CHECK(threw);
}

}  // namespace

int main() {
  Handles h;
  slab_holds_one_ring_with_closed_form_deviations<pcl::PointXYZ>(h);
  slab_holds_one_ring_with_closed_form_deviations<pcl::PointXYZI>(h);  // 32-byte records
  indices_and_planes(h);
  errors_throw(h);
  if (failures) {
    std::fprintf(stderr, "%d check(s) failed\n", failures);
    return 1;
  }
  std::printf("test_section_filter: all checks passed\n");
  return 0;
}
