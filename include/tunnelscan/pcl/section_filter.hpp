// tunnelscan::pcl::SectionFilter — a header-only PCL filter that keeps the
// points of a tunnel cross-section slab, over the tunnelscan C ABI.
//
//   tunnelscan::pcl::SectionFilter<pcl::PointXYZ> f;
//   f.setInputCloud(cloud);
//   f.setAlignment(alignment);     // borrowed tunnelscan_alignment*, must outlive f
//   f.setProfile(profile);         // optional borrowed tunnelscan_profile*
//   f.setStation(250.0);           // metres of chainage
//   f.setThickness(0.10);          // full slab thickness across the plane, metres
//   f.filter(section);             // the kept points, in input order
//   for (const auto &q : f.getSectionPoints()) { q.station, q.u, q.v, q.deviation }
//
// A point is kept when its distance to the cutting plane at the station is at
// most thickness / 2 and its distance from the centreline point C(station) is at
// most the extent (default 50 m). Section coordinates: u lateral, positive left
// of increasing station; v up in the plane; w signed distance from the plane
// along its normal (towards increasing station); deviation the signed distance
// from the design intrados, positive outside (NaN without a profile). Metres.
//
// Coordinates are read as the point type's float x, y, z (computed in double).
// Errors (no alignment, a station outside it, a bad thickness) throw
// pcl::PCLException carrying tunnelscan's message.
#ifndef TUNNELSCAN_PCL_SECTION_FILTER_HPP
#define TUNNELSCAN_PCL_SECTION_FILTER_HPP

#include <tunnelscan.h>

#include <pcl/exceptions.h>
#include <pcl/filters/filter.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace tunnelscan {
namespace pcl {

/// Section coordinates of a kept point.
struct SectionPoint {
  double station;    ///< the filter's station, metres of chainage
  double u;          ///< lateral, positive left, metres
  double v;          ///< up in the cutting plane, metres above C(station)
  double w;          ///< signed distance from the cutting plane, metres
  double deviation;  ///< from the design intrados, positive outside; NaN without a profile
};

/// Which plane cuts the section.
enum class Plane : std::uint32_t {
  Normal = TUNNELSCAN_PLANE_NORMAL,      ///< normal to the centreline tangent (the paper's)
  Vertical = TUNNELSCAN_PLANE_VERTICAL,  ///< vertical, normal to the tangent's horizontal part
};

template <typename PointT>
class SectionFilter : public ::pcl::Filter<PointT> {
  using Base = ::pcl::Filter<PointT>;
  using typename Base::PointCloud;
  using Base::filter_name_;
  using Base::indices_;
  using Base::input_;
  using Base::removed_indices_;
  using Base::extract_removed_indices_;

 public:
  /// `extract_removed_indices`: keep the indices of the points left out (getRemovedIndices()).
  explicit SectionFilter(bool extract_removed_indices = false) : Base(extract_removed_indices) {
    filter_name_ = "SectionFilter";
  }

  /// The centreline (borrowed; it must outlive the filter's use).
  void setAlignment(const tunnelscan_alignment *alignment) { alignment_ = alignment; }
  /// The design profile for deviations (borrowed; NULL: deviations are NaN).
  void setProfile(const tunnelscan_profile *profile) { profile_ = profile; }
  /// The station of the cut, metres of chainage.
  void setStation(double station) { params_.station = station; }
  double getStation() const { return params_.station; }
  /// Full slab thickness across the cutting plane, metres (> 0; default the
  /// library's, `tunnelscan_slab_params_default()`: 0.1).
  void setThickness(double thickness) { params_.thickness = thickness; }
  double getThickness() const { return params_.thickness; }
  /// Largest distance from C(station) of a kept point, metres (default the
  /// library's: 50).
  void setExtent(double extent) { params_.extent = extent; }
  double getExtent() const { return params_.extent; }
  /// The cutting plane (default Plane::Normal).
  void setPlane(Plane plane) { params_.plane = static_cast<std::uint32_t>(plane); }
  Plane getPlane() const { return static_cast<Plane>(params_.plane); }

  /// After filter(): one entry per output point, in the same order.
  const std::vector<SectionPoint> &getSectionPoints() const { return section_; }
  /// After filter(): the input-cloud index of each output point.
  const ::pcl::Indices &getKeptIndices() const { return kept_; }

 protected:
  void applyFilter(PointCloud &output) override {
    section_.clear();
    kept_.clear();
    removed_indices_->clear();
    output.clear();
    output.header = input_->header;
    if (alignment_ == nullptr) {
      throw ::pcl::PCLException("tunnelscan SectionFilter: setAlignment() was not called", __FILE__, "applyFilter", __LINE__);
    }
    // The selected points as a strided float array: the cloud itself when no
    // indices were given, else a packed copy of the chosen points.
    const std::size_t n = indices_->size();
    const float *xyz = nullptr;
    std::size_t stride = 0;
    std::vector<float> packed;
    if (n > 0 && this->fake_indices_) {
      xyz = &(*input_)[0].x;
      stride = sizeof(PointT);
    } else {
      packed.reserve(3 * n);
      for (const auto i : *indices_) {
        const PointT &p = (*input_)[i];
        packed.insert(packed.end(), {p.x, p.y, p.z});
      }
      xyz = packed.data();
    }
    tunnelscan_slab *slab = nullptr;
    check(tunnelscan_slab_new_f(alignment_, profile_, &params_, xyz, n, stride, &slab));
    const std::size_t *idx = nullptr;
    const tunnelscan_section_point *pts = nullptr;
    std::size_t count = 0;
    const tunnelscan_status st = tunnelscan_slab_get(slab, &idx, &pts, &count);
    if (st == TUNNELSCAN_STATUS_OK) {
      output.reserve(count);
      section_.reserve(count);
      kept_.reserve(count);
      for (std::size_t k = 0; k < count; ++k) {
        const auto i = (*indices_)[idx[k]];
        output.push_back((*input_)[i]);
        kept_.push_back(i);
        section_.push_back({params_.station, pts[k].u, pts[k].v, pts[k].w, pts[k].deviation});
      }
      if (extract_removed_indices_) {
        std::size_t k = 0;
        for (std::size_t j = 0; j < n; ++j) {
          if (k < count && idx[k] == j) {
            ++k;
          } else {
            removed_indices_->push_back((*indices_)[j]);
          }
        }
      }
    }
    tunnelscan_slab_free(slab);
    check(st);
    output.width = static_cast<std::uint32_t>(output.size());
    output.height = 1;
    output.is_dense = input_->is_dense;
  }

 private:
  static void check(tunnelscan_status st) {
    if (st == TUNNELSCAN_STATUS_OK) return;
    std::size_t len = 0;
    tunnelscan_last_error(nullptr, 0, &len);
    std::string msg(len + 1, '\0');
    tunnelscan_last_error(&msg[0], msg.size(), &len);
    msg.resize(len);
    throw ::pcl::PCLException("tunnelscan SectionFilter: " + msg, __FILE__, "applyFilter", __LINE__);
  }

  const tunnelscan_alignment *alignment_ = nullptr;
  const tunnelscan_profile *profile_ = nullptr;
  /// The library's default slab (`tunnelscan_slab_params_default()`), at station 0.
  static tunnelscan_slab_params defaultParams() {
    tunnelscan_slab_params p = tunnelscan_slab_params_default();
    p.station = 0.0;
    return p;
  }

  tunnelscan_slab_params params_ = defaultParams();
  std::vector<SectionPoint> section_;
  ::pcl::Indices kept_;
};

}  // namespace pcl
}  // namespace tunnelscan

#endif
