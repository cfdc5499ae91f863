/* The as-built axis through the C ABI (issue 23, item 3), against a tunnel
 * planted here in closed form.
 *
 * Geometry: a straight design alignment along +x (stations = x, u = y,
 * v = z) and a circle profile R = 2.75 m centred on it, no track bed. The
 * scan is that circle built off the design: its centre at u = 0.02 m,
 * v = -0.01 m, points evenly spread in station and angle with a +-1 mm
 * uniform radial noise (a fixed LCG).
 *
 *  - tunnelscan_axis_from_points_d / _f (PCL's 16-byte PointXYZ stride):
 *    the derived axis lies within 1 mm of the planted centre at every
 *    10 m, at the design's stations;
 *  - bad input: too few points (a degenerate-geometry status naming the
 *    count), NULL points and a NULL out-parameter.
 *
 * usage: test_axis */
#include "check.h"

#include <stdint.h>

#define STATIONS 1600 /* every 25 mm over 40 m */
#define PER_STATION 40
#define N (STATIONS * PER_STATION)

static const double PI = 3.14159265358979323846;
static const double R = 2.75, DU = 0.02, DV = -0.01, LENGTH = 40.0;

static uint64_t lcg_state = 777;
static double uniform(void) { /* [0, 1) */
  lcg_state = lcg_state * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(lcg_state >> 11) / 9007199254740992.0;
}

typedef struct {
  float x, y, z, pad; /* PCL's PointXYZ */
} point_xyz;

static double xyz[N * 3];
static point_xyz xyz_f[N];

static void check_axis(const tunnelscan_alignment *axis) {
  for (double s = 10.0; s <= 30.0; s += 10.0) {
    tunnelscan_frame f;
    CHECK_OK(tunnelscan_alignment_frame(axis, s, 0, &f));
    CHECK_NEAR(f.origin[0], s, 0.001);
    CHECK_NEAR(f.origin[1], DU, 0.001);
    CHECK_NEAR(f.origin[2], DV, 0.001);
  }
}

int main(void) {
  for (int i = 0; i < STATIONS; i++) {
    for (int k = 0; k < PER_STATION; k++) {
      const double s = (i + 0.5) * LENGTH / STATIONS;
      const double t = 2 * PI * (k + uniform()) / PER_STATION; /* crown-based, to +u */
      const double r = R + 0.002 * (uniform() - 0.5);
      double *p = &xyz[3 * (i * PER_STATION + k)];
      p[0] = s;
      p[1] = DU + r * sin(t);
      p[2] = DV + r * cos(t);
      xyz_f[i * PER_STATION + k] = (point_xyz){(float)p[0], (float)p[1], (float)p[2], 0.0f};
    }
  }
  const double stations[2] = {0.0, LENGTH};
  const double piles[6] = {0, 0, 0, LENGTH, 0, 0};
  tunnelscan_alignment *design = NULL;
  tunnelscan_profile *circle = NULL;
  CHECK_OK(tunnelscan_alignment_from_arrays(stations, piles, 2, &design));
  CHECK_OK(tunnelscan_profile_new_circle(R, 0.3, 0.0, NAN, &circle));

  tunnelscan_alignment *axis = NULL;
  CHECK_OK(tunnelscan_axis_from_points_d(xyz, N, 0, design, circle, 1.0, &axis));
  if (axis) check_axis(axis);
  tunnelscan_alignment_free(axis);

  axis = NULL;
  CHECK_OK(tunnelscan_axis_from_points_f(&xyz_f[0].x, N, sizeof(point_xyz), design, circle, 1.0, &axis));
  if (axis) check_axis(axis);
  tunnelscan_alignment_free(axis);

  /* Bad input: each a status and a message, the out-parameter untouched. */
  axis = NULL;
  CHECK(tunnelscan_axis_from_points_d(xyz, 10, 0, design, circle, 1.0, &axis) == TUNNELSCAN_STATUS_DEGENERATE);
  CHECK(last_error_has("10 points") && axis == NULL);
  CHECK(tunnelscan_axis_from_points_d(NULL, N, 0, design, circle, 1.0, &axis) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_axis_from_points_d(xyz, N, 0, design, circle, 1.0, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(axis == NULL);

  tunnelscan_profile_free(circle);
  tunnelscan_alignment_free(design);
  if (check_failures) {
    fprintf(stderr, "test_axis: %d check(s) failed\n", check_failures);
    return 1;
  }
  printf("test_axis: ok\n");
  return 0;
}
