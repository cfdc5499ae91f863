// Where is a scan point? Station, offsets and deviation from the design.
#include <tunnelscan.h>

#include <cmath>
#include <cstdio>

int main() {
  const double stations[] = {0, 50, 100}, piles[] = {0, 0, 0, 50, 0, 0, 100, 0, 0};
  tunnelscan_alignment *alignment = nullptr;
  tunnelscan_profile *profile = nullptr;
  if (tunnelscan_alignment_from_arrays(stations, piles, 3, &alignment) != TUNNELSCAN_STATUS_OK ||
      tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &profile) != TUNNELSCAN_STATUS_OK) {
    char msg[256];
    tunnelscan_last_error(msg, sizeof msg, nullptr);
    std::fprintf(stderr, "tunnelscan: %s\n", msg);
    return 1;
  }
  const double point[3] = {25.0, 0.0, 1.56 + 4.1};  // 0.1 m above the crown
  tunnelscan_point_deviation d;
  tunnelscan_deviation_d(alignment, profile, point, 1, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, &d, nullptr);
  std::printf("station %.3f u %.3f v %.3f deviation %+.3f\n", d.station, d.u, d.v, d.deviation);
  tunnelscan_profile_free(profile);
  tunnelscan_alignment_free(alignment);
  return d.deviation > 0.0999 && d.deviation < 0.1001 ? 0 : 1;
}
