/* The ring fit and the Ring/Segment labels through the C ABI (issue 21,
 * item 9), against truth planted here in closed form, the tunnelscan CLI, and
 * the bad-input rows of the issue.
 *
 * Geometry: a straight alignment along +x (stations = x, u = y, v = z), a
 * circle profile R = 2.75 m centred on the axis with a track bed at v = -2,
 * rings of 1.2 m from station 2.0 numbered from 101, six segment joints
 * every 60 degrees with key 0. Each of the first RINGS rings is a planted
 * ellipse: centre offset (du, dv), semi-axes R(1 + e) and R(1 - e) (ovality
 * = 2e), major axis at phi from the horizontal; its points are evenly spread
 * in station and angle, with a +-1.5 mm uniform radial noise (a fixed LCG),
 * an occluded sector (a cable tray from 100 to 125 degrees) and nothing
 * below the bed.
 *
 *  - tunnelscan_rings_fit_d / _f: offsets and chords within 1 mm of the
 *    closed form, ovality within 0.2 per mille, the axis within 2 degrees
 *    where the ovality is at least 2 per mille;
 *  - tunnelscan_rings_json equals, byte for byte, what `tunnelscan rings`
 *    prints for the same points written to a LAS file here;
 *  - tunnelscan_rings_label_d and the stream labeller: each point's ring by
 *    its station, its segment by its angle;
 *  - bad input: NULL handles, a ring of 2 points, a circle of radius 0, a
 *    ring log with decreasing stations, an arch profile, bad options; each
 *    the right status and a message naming the input.
 *
 * usage: test_rings <scratch directory> <tunnelscan CLI> */
#define _POSIX_C_SOURCE 200809L /* popen */
#include "check.h"

#include <stdint.h>

#define RINGS 8
#define PER_RING 4000
#define JOINTS 6

static const double PI = 3.14159265358979323846;
static const double R = 2.75, WIDTH = 1.2, FIRST = 2.0, BED = -2.0;
static const double JOINTS_DEG[JOINTS] = {0, 60, 120, 180, 240, 300};

typedef struct {
  double du, dv, e, phi_deg;
} planted;

static planted truth[RINGS];

static uint64_t lcg_state = 12345;
static double uniform(void) { /* [0, 1) */
  lcg_state = lcg_state * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(lcg_state >> 11) / 9007199254740992.0;
}

/* The ellipse of ring k at the crown-based angle t (radians, positive to
 * +u) about its centre: the point's distance from the centre in that
 * direction, closed form a b / sqrt((b cos a)^2 + (a sin a)^2), with the
 * direction's angle a from the major axis. */
static double ellipse_radius(const planted *p, double t) {
  const double a = R * (1 + p->e), b = R * (1 - p->e);
  const double from_u = PI / 2 - t; /* the direction's angle from +u towards +v */
  const double al = from_u - p->phi_deg * PI / 180;
  return a * b / sqrt(pow(b * cos(al), 2) + pow(a * sin(al), 2));
}

/* The planted rings' points, x y z packed; returns the count. */
static size_t make_points(double *xyz) {
  size_t n = 0;
  int k, i;
  for (k = 0; k < RINGS; k++) {
    planted *p = &truth[k];
    p->du = 0.004 * sin(1.3 * k + 0.2);
    p->dv = -0.003 * cos(0.7 * k);
    p->e = 0.0005 + 0.0006 * k; /* ovality 1 to 9.4 per mille */
    p->phi_deg = -60 + 17.0 * k;
  }
  for (k = 0; k < RINGS; k++) {
    const planted *p = &truth[k];
    for (i = 0; i < PER_RING; i++) {
      const double s = FIRST + WIDTH * (k + (i + 0.5) / PER_RING);
      const double deg = fmod(i * 137.50776405, 360.0) - 180.0;
      const double t = deg * PI / 180;
      const double r = ellipse_radius(p, t) + 0.003 * (uniform() - 0.5);
      const double u = p->du + r * sin(t), v = p->dv + r * cos(t);
      if (deg >= 100 && deg < 125) continue; /* the cable tray */
      if (v < BED + 0.1) continue;             /* under the track bed */
      xyz[3 * n] = s;
      xyz[3 * n + 1] = u;
      xyz[3 * n + 2] = v;
      n++;
    }
  }
  return n;
}

static tunnelscan_alignment *line_alignment(void) {
  const double st[3] = {0, 15, 30}, xyz[9] = {0, 0, 0, 15, 0, 0, 30, 0, 0};
  tunnelscan_alignment *a = NULL;
  CHECK_OK(tunnelscan_alignment_from_arrays(st, xyz, 3, &a));
  return a;
}

/* The closed-form chord through the centre at the angle from +u (radians). */
static double chord(const planted *p, double from_u) { return 2 * ellipse_radius(p, PI / 2 - from_u); }

static void check_against_truth(const tunnelscan_rings *rings, const char *what) {
  size_t n = 0, nj = 0;
  double worst_offset = 0, worst_diameter = 0, worst_ovality = 0, worst_axis = 0;
  int k;
  CHECK_OK(tunnelscan_rings_count(rings, &n, &nj));
  CHECK(n >= RINGS);
  for (k = 0; k < RINGS; k++) {
    const planted *p = &truth[k];
    tunnelscan_ring_fit f;
    double axis;
    CHECK_OK(tunnelscan_rings_ring(rings, (size_t)k, &f));
    CHECK(f.ring == 101 + k);
    CHECK(f.fit == TUNNELSCAN_FIT_ELLIPSE);
    CHECK_NEAR(f.station, FIRST + WIDTH * (k + 0.5), 1e-9);
    CHECK_NEAR(f.offset_u, p->du, 0.001);
    CHECK_NEAR(f.offset_v, p->dv, 0.001);
    CHECK_NEAR(f.diameter_h, chord(p, 0), 0.001);
    CHECK_NEAR(f.diameter_v, chord(p, PI / 2), 0.001);
    CHECK_NEAR(f.major, 2 * R * (1 + p->e), 0.001);
    CHECK_NEAR(f.minor, 2 * R * (1 - p->e), 0.001);
    CHECK_NEAR(f.ovality, 2 * p->e, 0.0002);
    CHECK(f.rms < 0.0012 && f.points > PER_RING / 2);
    axis = fmod(f.major_axis_deg - p->phi_deg + 270.0, 180.0) - 90.0; /* modulo 180 */
    if (2 * p->e >= 0.002) {
      CHECK(fabs(axis) <= 2.0);
      worst_axis = fmax(worst_axis, fabs(axis));
    }
    worst_offset = fmax(worst_offset, fmax(fabs(f.offset_u - p->du), fabs(f.offset_v - p->dv)));
    worst_diameter = fmax(worst_diameter, fmax(fabs(f.diameter_h - chord(p, 0)), fabs(f.diameter_v - chord(p, PI / 2))));
    worst_ovality = fmax(worst_ovality, fabs(f.ovality - 2 * p->e));
  }
  printf("%s: %d planted rings, worst errors: offset %.2f mm, diameter %.2f mm, ovality %.3f per mille, axis %.2f deg (ovality >= 2 per mille)\n",
         what, RINGS, 1000 * worst_offset, 1000 * worst_diameter, 1000 * worst_ovality, worst_axis);
}

static void test_fit(tunnelscan_alignment *a, tunnelscan_profile *circle, tunnelscan_ring_layout *layout, const double *xyz, size_t n) {
  tunnelscan_rings *rings = NULL;
  tunnelscan_ring_counts counts;
  tunnelscan_ring_fit f;
  tunnelscan_joint_step j;
  tunnelscan_joint_sector sectors[64];
  size_t nr = 0, nj = 0, ns = 0, len = 0, i;
  char reason[256];
  float *fxyz = malloc(sizeof(float) * 4 * n);

  CHECK_OK(tunnelscan_rings_fit_d(a, circle, layout, NULL, xyz, n, 0, &rings));
  check_against_truth(rings, "double");
  CHECK_OK(tunnelscan_rings_count(rings, &nr, &nj));
  /* The layout runs to the alignment's end (30 m): 24 rings, the ones past
   * the data empty with a reason. */
  CHECK(nr == 24);
  CHECK(nj == (nr - 1) + nr * JOINTS);
  CHECK_OK(tunnelscan_rings_ring(rings, nr - 1, &f));
  CHECK(f.fit == TUNNELSCAN_FIT_NONE && isnan(f.offset_u) && isnan(f.ovality) && f.points == 0);
  CHECK_OK(tunnelscan_rings_reason(rings, nr - 1, reason, sizeof reason, &len));
  CHECK(strstr(reason, "no points") != NULL && len == strlen(reason));
  CHECK_OK(tunnelscan_rings_reason(rings, 0, reason, sizeof reason, &len));
  CHECK(len == 0 && reason[0] == 0);
  CHECK_OK(tunnelscan_rings_counts(rings, &counts));
  CHECK(counts.kept == n && counts.flagged == 0);
  /* Joint 0: between rings 101 and 102, sectors of 10 degrees. */
  CHECK_OK(tunnelscan_rings_joint(rings, 0, &j));
  CHECK(j.kind == TUNNELSCAN_JOINT_RING && j.ring == 101 && j.next_ring == 102 && j.sector_count == 36);
  CHECK_NEAR(j.station, FIRST + WIDTH, 1e-9);
  CHECK(isnan(j.angle_deg) && !isnan(j.max_step));
  CHECK(tunnelscan_rings_joint_sectors(rings, 0, sectors, 2, &ns) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(ns == 36);
  CHECK_OK(tunnelscan_rings_joint_sectors(rings, 0, sectors, 64, &ns));
  CHECK(sectors[0].from_deg == -180.0 && sectors[35].to_deg == 180.0);
  /* The first segment joint: ring 101 at 0 degrees. */
  CHECK_OK(tunnelscan_rings_joint(rings, nr - 1, &j));
  CHECK(j.kind == TUNNELSCAN_JOINT_SEGMENT && j.ring == 101 && j.next_ring == 101 && j.angle_deg == 0.0 && j.sector_count == 1);
  CHECK(tunnelscan_rings_ring(rings, nr, &f) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("ring index 24 is out of range"));
  CHECK(tunnelscan_rings_joint(rings, nj, &j) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_rings_ring(NULL, 0, &f) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("rings"));
  CHECK(tunnelscan_rings_json(rings, reason, 4, &len) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(len > 1000);
  tunnelscan_rings_free(rings);

  /* float, PCL PointXYZ layout (stride 16). */
  for (i = 0; i < n; i++) {
    fxyz[4 * i] = (float)xyz[3 * i];
    fxyz[4 * i + 1] = (float)xyz[3 * i + 1];
    fxyz[4 * i + 2] = (float)xyz[3 * i + 2];
    fxyz[4 * i + 3] = 1.0f;
  }
  rings = NULL;
  CHECK_OK(tunnelscan_rings_fit_f(a, circle, layout, NULL, fxyz, n, 16, &rings));
  check_against_truth(rings, "float");
  tunnelscan_rings_free(rings);
  free(fxyz);
}

/* The crown-based angle of (u, v) in [0, 360). */
static double angle_deg(double u, double v) {
  const double d = atan2(u, v) * 180 / PI;
  return d < 0 ? d + 360 : d;
}

static void test_labels(tunnelscan_alignment *a, tunnelscan_profile *circle, tunnelscan_ring_layout *layout, const double *xyz, size_t n) {
  uint32_t *ring = malloc(sizeof(uint32_t) * (n + 3)), *seg = malloc(sizeof(uint32_t) * (n + 3));
  double *pts = malloc(sizeof(double) * 3 * (n + 3));
  tunnelscan_ring_labeller *labeller = NULL;
  size_t labelled = 0, i, checked = 0;

  memcpy(pts, xyz, sizeof(double) * 3 * n);
  /* On the bed, before the layout, and far off the alignment. */
  pts[3 * n] = 5.0, pts[3 * n + 1] = 0.5, pts[3 * n + 2] = BED;
  pts[3 * n + 3] = 1.0, pts[3 * n + 4] = 0.0, pts[3 * n + 5] = R;
  pts[3 * n + 6] = 5.0, pts[3 * n + 7] = 40.0, pts[3 * n + 8] = 0.0;
  CHECK_OK(tunnelscan_rings_label_d(a, circle, layout, NULL, pts, n + 3, 0, ring, seg, &labelled));
  CHECK(labelled == n + 1);
  CHECK(ring[n] == 103 && seg[n] == TUNNELSCAN_LABEL_NONE);
  CHECK(ring[n + 1] == TUNNELSCAN_LABEL_NONE && seg[n + 1] == TUNNELSCAN_LABEL_NONE);
  CHECK(ring[n + 2] == TUNNELSCAN_LABEL_NONE && seg[n + 2] == TUNNELSCAN_LABEL_NONE);
  for (i = 0; i < n; i++) {
    const double s = pts[3 * i], deg = angle_deg(pts[3 * i + 1], pts[3 * i + 2]);
    const uint32_t want_ring = 101 + (uint32_t)floor((s - FIRST) / WIDTH);
    const double rel = fmod(deg, 60.0);
    CHECK(ring[i] == want_ring);
    if (rel > 1e-6 && rel < 60 - 1e-6) { /* not on a joint */
      CHECK(seg[i] == 1 + (uint32_t)(deg / 60.0));
      checked++;
    }
  }
  CHECK(checked > n - 10);

  /* float, PCL PointXYZ layout: the same labels but where rounding to float
   * (a micrometre) moves a point across a joint. */
  {
    float *fp = malloc(sizeof(float) * 4 * (n + 3));
    uint32_t *fring = malloc(sizeof(uint32_t) * (n + 3)), *fseg = malloc(sizeof(uint32_t) * (n + 3));
    size_t differ = 0;
    for (i = 0; i < n + 3; i++) {
      fp[4 * i] = (float)pts[3 * i], fp[4 * i + 1] = (float)pts[3 * i + 1], fp[4 * i + 2] = (float)pts[3 * i + 2], fp[4 * i + 3] = 0.0f;
    }
    CHECK_OK(tunnelscan_rings_label_f(a, circle, layout, NULL, fp, n + 3, 4 * sizeof(float), fring, fseg, &labelled));
    CHECK(labelled == n + 1);
    for (i = 0; i < n + 3; i++) differ += fring[i] != ring[i] || fseg[i] != seg[i];
    CHECK(differ < 5);
    free(fp), free(fring), free(fseg);
  }

  /* The stream labeller, one point per call, gives the same labels. */
  CHECK_OK(tunnelscan_ring_labeller_new(a, circle, layout, NULL, &labeller));
  for (i = 0; i < n + 3; i += 7) {
    uint32_t r1 = 0, s1 = 0;
    CHECK_OK(tunnelscan_ring_labeller_run_d(labeller, pts + 3 * i, 1, 0, &r1, &s1, NULL));
    CHECK(r1 == ring[i] && s1 == seg[i]);
  }
  {
    const float fp[4] = {5.0f, 0.0f, (float)R, 0.0f};
    uint32_t r1 = 0, s1 = 0;
    CHECK_OK(tunnelscan_ring_labeller_run_f(labeller, fp, 1, 16, &r1, &s1, &labelled));
    CHECK(r1 == 103 && s1 == 1 && labelled == 1);
  }
  CHECK(tunnelscan_ring_labeller_run_d(labeller, pts, 1, 0, NULL, seg, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("out_ring"));
  CHECK(tunnelscan_ring_labeller_run_d(NULL, pts, 1, 0, ring, seg, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("labeller"));
  tunnelscan_ring_labeller_free(labeller);
  tunnelscan_ring_labeller_free(NULL);
  free(ring), free(seg), free(pts);
}

/* --- the CLI on the same points, as a LAS 1.2 file written here --- */

static void put_u16(unsigned char *b, unsigned v) { b[0] = (unsigned char)v, b[1] = (unsigned char)(v >> 8); }
static void put_u32(unsigned char *b, uint32_t v) {
  int i;
  for (i = 0; i < 4; i++) b[i] = (unsigned char)(v >> (8 * i));
}
static void put_f64(unsigned char *b, double v) { memcpy(b, &v, 8); } /* little-endian host, as LAS */

/* Writes the points as LAS 1.2, point format 0, scale 0.1 mm, offset 0, and
 * replaces each coordinate by the value a reader decodes. */
static int write_las(const char *path, double *xyz, size_t n) {
  unsigned char h[227] = {0}, rec[20];
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
  const double scale = 0.0001;
  size_t i;
  int c;
  FILE *f = fopen(path, "wb");
  if (!f) return 0;
  for (i = 0; i < n; i++)
    for (c = 0; c < 3; c++) {
      double *x = &xyz[3 * i + c];
      *x = (double)(int32_t)lround(*x / scale) * scale + 0.0;
      if (*x < lo[c]) lo[c] = *x;
      if (*x > hi[c]) hi[c] = *x;
    }
  memcpy(h, "LASF", 4);
  h[24] = 1, h[25] = 2;
  memcpy(h + 26, "tunnelscan test_rings", 21);
  put_u16(h + 94, 227);
  put_u32(h + 96, 227);
  h[104] = 0;
  put_u16(h + 105, 20);
  put_u32(h + 107, (uint32_t)n);
  put_u32(h + 111, (uint32_t)n);
  for (c = 0; c < 3; c++) {
    put_f64(h + 131 + 8 * c, scale);
    put_f64(h + 155 + 8 * c, 0.0);
    put_f64(h + 179 + 16 * c, hi[c]);
    put_f64(h + 187 + 16 * c, lo[c]);
  }
  fwrite(h, 1, sizeof h, f);
  for (i = 0; i < n; i++) {
    memset(rec, 0, sizeof rec);
    for (c = 0; c < 3; c++) put_u32(rec + 4 * c, (uint32_t)(int32_t)lround(xyz[3 * i + c] / scale));
    rec[14] = 1 | 1 << 3; /* return 1 of 1 */
    fwrite(rec, 1, sizeof rec, f);
  }
  return fclose(f) == 0;
}

static void write_text(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) {
    fprintf(stderr, "cannot write %s\n", path);
    exit(2);
  }
  fputs(text, f);
  fclose(f);
}

static void test_json_matches_the_cli(const char *dir, const char *cli, tunnelscan_alignment *a, tunnelscan_profile *circle,
                                      tunnelscan_ring_layout *layout, const double *xyz, size_t n) {
  char las[1024], piles[1024], profile[1024], cmd[4096];
  double *q = malloc(sizeof(double) * 3 * n);
  tunnelscan_rings *rings = NULL;
  size_t len = 0, got = 0;
  char *mine, *theirs = malloc(1 << 22);
  FILE *p;

  memcpy(q, xyz, sizeof(double) * 3 * n);
  snprintf(las, sizeof las, "%s/rings.las", dir);
  snprintf(piles, sizeof piles, "%s/rings-axis.csv", dir);
  snprintf(profile, sizeof profile, "%s/rings-circle.toml", dir);
  CHECK(write_las(las, q, n));
  write_text(piles, "station,x,y,z\n0,0,0,0\n15,15,0,0\n30,30,0,0\n");
  write_text(profile, "kind = \"circle\"\nradius = 2.75\nlining_thickness = 0.3\ninvert = -2.0\n");
  snprintf(cmd, sizeof cmd,
           "'%s' rings --alignment '%s' --profile '%s' --ring-width 1.2 --first-station 2 --first-ring 101 "
           "--joints-deg 0,60,120,180,240,300 --scan '%s' --out '%s/rings-out' --quiet",
           cli, piles, profile, las, dir);
  p = popen(cmd, "r");
  CHECK(p != NULL);
  if (p) {
    got = fread(theirs, 1, (1 << 22) - 1, p);
    CHECK(pclose(p) == 0);
  }
  while (got > 0 && theirs[got - 1] == '\n') got--;
  theirs[got] = 0;

  CHECK_OK(tunnelscan_rings_fit_d(a, circle, layout, NULL, q, n, 0, &rings));
  CHECK(tunnelscan_rings_json(rings, NULL, 0, &len) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  mine = malloc(len + 1);
  CHECK_OK(tunnelscan_rings_json(rings, mine, len + 1, &len));
  CHECK(len == strlen(mine));
  CHECK(got > 1000 && strcmp(mine, theirs) == 0);
  if (strcmp(mine, theirs) != 0) fprintf(stderr, "C ABI: %.300s\nCLI:   %.300s\n", mine, theirs);
  printf("JSON of tunnelscan_rings_json and `tunnelscan rings`: %zu bytes, %s\n", len, strcmp(mine, theirs) == 0 ? "identical" : "DIFFERENT");
  tunnelscan_rings_free(rings);
  free(mine), free(theirs), free(q);
}

/* --- bad input --- */

static void test_bad_input(const char *dir, tunnelscan_alignment *a, tunnelscan_profile *circle, tunnelscan_ring_layout *layout) {
  tunnelscan_rings *rings = NULL;
  tunnelscan_ring_layout *bad_layout = NULL;
  tunnelscan_profile *bad_profile = NULL, *arch = NULL;
  tunnelscan_ring_labeller *labeller = NULL;
  tunnelscan_ring_options o = tunnelscan_ring_options_default();
  char path[1024], reason[256];
  const double two[6] = {5.0, 1.375, 2.381569860407206, 5.1, R, 0.0}; /* ring 103 at 30 and 90 degrees */
  uint32_t ring[2], seg[2];

  /* NULL handles name the argument; nothing is made. */
  CHECK(tunnelscan_rings_fit_d(NULL, circle, layout, NULL, two, 2, 0, &rings) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("alignment") && rings == NULL);
  CHECK(tunnelscan_rings_fit_d(a, NULL, layout, NULL, two, 2, 0, &rings) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("profile") && rings == NULL);
  CHECK(tunnelscan_rings_fit_d(a, circle, NULL, NULL, two, 2, 0, &rings) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("layout") && rings == NULL);
  CHECK(tunnelscan_rings_fit_d(a, circle, layout, NULL, NULL, 2, 0, &rings) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("xyz") && rings == NULL);
  CHECK(tunnelscan_rings_fit_d(a, circle, layout, NULL, two, 2, 0, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("out"));
  CHECK(tunnelscan_rings_label_d(a, circle, NULL, NULL, two, 2, 0, ring, seg, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("layout"));
  CHECK(tunnelscan_ring_labeller_new(a, circle, layout, NULL, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);

  /* A ring of 2 points: the ring has nulls and the reason. */
  CHECK_OK(tunnelscan_rings_fit_d(a, circle, layout, NULL, two, 2, 0, &rings));
  {
    tunnelscan_ring_fit f;
    size_t len = 0;
    CHECK_OK(tunnelscan_rings_ring(rings, 2, &f));
    CHECK(f.ring == 103 && f.fit == TUNNELSCAN_FIT_NONE && isnan(f.offset_u) && isnan(f.diameter_h) && isnan(f.rms));
    CHECK_OK(tunnelscan_rings_reason(rings, 2, reason, sizeof reason, &len));
    CHECK(strstr(reason, "2 points, too few for a circle") != NULL);
    printf("a ring of 2 points: fit none, reason \"%s\"\n", reason);
    CHECK(tunnelscan_rings_reason(rings, 2, reason, 5, &len) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
    CHECK(len == strlen("2 points, too few for a circle (at least 3 not on one line)"));
  }
  tunnelscan_rings_free(rings);
  rings = NULL;

  /* A circle of radius 0, made directly or read from a file. */
  CHECK(tunnelscan_profile_new_circle(0.0, 0.3, 0.0, NAN, &bad_profile) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("radius") && bad_profile == NULL);
  snprintf(path, sizeof path, "%s/radius0.toml", dir);
  write_text(path, "kind = \"circle\"\nradius = 0\nlining_thickness = 0.3\n");
  CHECK(tunnelscan_profile_from_toml(path, &bad_profile) != TUNNELSCAN_STATUS_OK);
  CHECK(last_error_has("radius") && last_error_has("radius0.toml") && bad_profile == NULL);
  CHECK(tunnelscan_profile_new_circle(2.75, 0.3, 0.0, -3.0, &bad_profile) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("invert") && bad_profile == NULL);

  /* Not a circle. */
  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &arch));
  CHECK(tunnelscan_rings_fit_d(a, arch, layout, NULL, two, 2, 0, &rings) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("circle") && rings == NULL);
  CHECK(tunnelscan_ring_labeller_new(a, arch, layout, NULL, &labeller) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(labeller == NULL);
  tunnelscan_profile_free(arch);

  /* Ring logs with decreasing stations, from arrays and from a file. */
  {
    const int64_t numbers[3] = {1, 2, 3};
    const double stations[3] = {0.0, 1.2, 1.1};
    CHECK(tunnelscan_ring_layout_from_arrays(numbers, stations, NULL, 3, NAN, NULL, 0, &bad_layout) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
    CHECK(last_error_has("ring 3") && last_error_has("1.1") && bad_layout == NULL);
  }
  snprintf(path, sizeof path, "%s/decreasing.csv", dir);
  write_text(path, "ring,station\n1,0.0\n2,1.2\n3,1.1\n");
  CHECK(tunnelscan_ring_layout_from_csv(path, NAN, NULL, 0, &bad_layout) == TUNNELSCAN_STATUS_PARSE_ERROR);
  CHECK(last_error_has("decreasing.csv") && last_error_has("ring 3") && bad_layout == NULL);
  CHECK(tunnelscan_ring_layout_new_regular(0.0, 1, 0.0, 10.0, NULL, 0, &bad_layout) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("ring width") && bad_layout == NULL);
  {
    const double joints[2] = {0.0, 360.0};
    CHECK(tunnelscan_ring_layout_new_regular(1.2, 1, 0.0, 10.0, joints, 2, &bad_layout) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
    CHECK(last_error_has("joints_deg") && bad_layout == NULL);
    CHECK(tunnelscan_ring_layout_new_regular(1.2, 1, 0.0, 10.0, NULL, 2, &bad_layout) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
    CHECK(last_error_has("joints_deg"));
  }
  /* A ring log as built, read back. */
  snprintf(path, sizeof path, "%s/log.csv", dir);
  write_text(path, "ring,station,key_deg\n7,10.0,15\n8,11.2,-15\n");
  CHECK_OK(tunnelscan_ring_layout_from_csv(path, 1.5, JOINTS_DEG, JOINTS, &bad_layout));
  {
    tunnelscan_ring r;
    size_t count = 0;
    CHECK_OK(tunnelscan_ring_layout_count(bad_layout, &count));
    CHECK(count == 2);
    CHECK_OK(tunnelscan_ring_layout_ring(bad_layout, 1, &r));
    CHECK(r.number == 8 && r.start == 11.2 && r.end == 12.7 && r.key_deg == -15.0);
    CHECK(tunnelscan_ring_layout_ring(bad_layout, 2, &r) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  }
  tunnelscan_ring_layout_free(bad_layout);
  bad_layout = NULL;

  /* Negative ring numbers cannot be uint32 labels. */
  CHECK_OK(tunnelscan_ring_layout_new_regular(1.2, -5, 2.0, 10.0, NULL, 0, &bad_layout));
  CHECK(tunnelscan_rings_label_d(a, circle, bad_layout, NULL, two, 2, 0, ring, seg, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("ring number = -5"));
  tunnelscan_ring_layout_free(bad_layout);

  /* Options out of range name the option. */
  o.band = -1.0;
  CHECK(tunnelscan_rings_fit_d(a, circle, layout, &o, two, 2, 0, &rings) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("band") && rings == NULL);
  o = tunnelscan_ring_options_default();
  o.min_ellipse_points = 3;
  CHECK(tunnelscan_rings_fit_d(a, circle, layout, &o, two, 2, 0, &rings) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("ellipse min points"));
  o = tunnelscan_ring_options_default();
  o.joint_window = 0.0;
  CHECK(tunnelscan_rings_fit_d(a, circle, layout, &o, two, 2, 0, &rings) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("joint window"));
  o = tunnelscan_ring_options_default();
  o.plane = 9;
  CHECK(tunnelscan_rings_label_d(a, circle, layout, &o, two, 2, 0, ring, seg, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("plane = 9"));
  CHECK(tunnelscan_rings_fit_d(a, circle, layout, NULL, two, 2, 4, &rings) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("stride 4") && rings == NULL);
}

int main(int argc, char **argv) {
  double *xyz = malloc(sizeof(double) * 3 * RINGS * PER_RING);
  tunnelscan_alignment *a;
  tunnelscan_profile *circle = NULL;
  tunnelscan_ring_layout *layout = NULL;
  tunnelscan_ring_options o = tunnelscan_ring_options_default();
  size_t n;

  if (argc != 3) {
    fprintf(stderr, "usage: %s <scratch directory> <tunnelscan CLI>\n", argv[0]);
    return 2;
  }
  /* The defaults are `tunnelscan rings`'s (README, --help). */
  CHECK(o.plane == TUNNELSCAN_PLANE_NORMAL && o.band == 0.1 && o.inlier_distance == 0.015 && o.min_ellipse_points == 20);
  CHECK(o.min_ellipse_coverage_deg == 180.0 && o.joint_sector_deg == 10.0 && o.joint_window == 0.15 && o.seed == 21);

  n = make_points(xyz);
  a = line_alignment();
  CHECK_OK(tunnelscan_profile_new_circle(R, 0.3, 0.0, BED, &circle));
  CHECK_OK(tunnelscan_ring_layout_new_regular(WIDTH, 101, FIRST, 30.0, JOINTS_DEG, JOINTS, &layout));

  test_fit(a, circle, layout, xyz, n);
  test_labels(a, circle, layout, xyz, n);
  test_json_matches_the_cli(argv[1], argv[2], a, circle, layout, xyz, n);
  test_bad_input(argv[1], a, circle, layout);

  tunnelscan_ring_layout_free(layout);
  tunnelscan_profile_free(circle);
  tunnelscan_alignment_free(a);
  free(xyz);
  if (check_failures) {
    fprintf(stderr, "%d check(s) failed\n", check_failures);
    return 1;
  }
  printf("test_rings: all checks passed (%zu points in %d planted rings)\n", n, RINGS);
  return 0;
}
