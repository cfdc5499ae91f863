/* Exercises every export of the C ABI against closed forms, and its error
 * paths: NULL arguments, bad data, too-small buffers, a forced internal panic.
 *
 * Geometry: a straight alignment along +x (stations = x), so the section frame
 * is t = x, u = y (left), v = z, and a point (x, y, z) sits at station x with
 * u = y, v = z. The profile is the paper's arch: h = 1.56, r = 4.2, d = 0.2,
 * intrados radius a = 4.0 centred (0, h).
 *
 * usage: test_abi <scratch directory> */
#include "check.h"

#include <stdint.h>

/* Exported only by the test copy of the library (cargo feature debug-panic),
 * so not declared in the installed header. */
tunnelscan_status tunnelscan_debug_force_panic(void);

static const double A = 4.0, H = 1.56;

static void write_file(const char *path, const char *text) {
  FILE *f = fopen(path, "w");
  if (!f) {
    fprintf(stderr, "cannot write %s\n", path);
    exit(2);
  }
  fputs(text, f);
  fclose(f);
}

static tunnelscan_alignment *straight_alignment(void) {
  const double stations[3] = {0.0, 50.0, 100.0};
  const double xyz[9] = {0, 0, 0, 50, 0, 0, 100, 0, 0};
  tunnelscan_alignment *a = NULL;
  CHECK_OK(tunnelscan_alignment_from_arrays(stations, xyz, 3, &a));
  return a;
}

static void test_version_and_errors(void) {
  char buf[8];
  size_t n = 0;
  CHECK(strcmp(tunnelscan_version(), TUNNELSCAN_VERSION_STRING) == 0);
  CHECK(TUNNELSCAN_VERSION_NUMBER == TUNNELSCAN_VERSION_MAJOR * 10000 + TUNNELSCAN_VERSION_MINOR * 100 + TUNNELSCAN_VERSION_PATCH);

  /* A forced internal panic is a status, never an abort. */
  CHECK(tunnelscan_debug_force_panic() == TUNNELSCAN_STATUS_PANIC);
  CHECK(last_error_has("internal error"));
  /* Truncation: the full length is reported, the buffer holds a prefix. */
  CHECK(tunnelscan_last_error(buf, sizeof buf, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(n > sizeof buf && strlen(buf) == sizeof buf - 1);
  CHECK(tunnelscan_last_error(NULL, 0, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
}

static void test_alignment(const char *dir) {
  char path[1024];
  tunnelscan_alignment *a = straight_alignment(), *from_csv = NULL, *bad = NULL;
  tunnelscan_frame f;
  double s0 = -1, s1 = -1;

  CHECK_OK(tunnelscan_alignment_range(a, &s0, &s1));
  CHECK(s0 == 0.0 && s1 == 100.0);
  CHECK_OK(tunnelscan_alignment_frame(a, 30.0, TUNNELSCAN_PLANE_NORMAL, &f));
  CHECK_NEAR(f.origin[0], 30.0, 1e-12);
  CHECK_NEAR(f.tangent[0], 1.0, 1e-12);
  CHECK_NEAR(f.lateral[1], 1.0, 1e-12); /* u points left of +x: +y */
  CHECK_NEAR(f.up[2], 1.0, 1e-12);
  CHECK_NEAR(f.normal[0], 1.0, 1e-12);

  /* Piles CSV, georeferenced: the same line shifted to x = 500 000. */
  snprintf(path, sizeof path, "%s/piles.csv", dir);
  write_file(path, "station,x,y,z\n0,500000,3400000,300\n50,500050,3400000,300\n100,500100,3400000,300\n");
  CHECK_OK(tunnelscan_alignment_from_piles_csv(path, &from_csv));
  {
    const double p[3] = {500037.25, 3400002.0, 303.0};
    tunnelscan_location loc;
    size_t located = 0;
    CHECK_OK(tunnelscan_alignment_locate_d(from_csv, p, 1, 0, TUNNELSCAN_PLANE_NORMAL, &loc, &located));
    CHECK(located == 1);
    CHECK_NEAR(loc.station, 37.25, 1e-9);
    CHECK_NEAR(loc.u, 2.0, 1e-9);
    CHECK_NEAR(loc.v, 3.0, 1e-9);
    CHECK_NEAR(loc.distance, sqrt(13.0), 1e-9);
  }
  tunnelscan_alignment_free(from_csv);

  /* A LandXML design file (northing before easting), recognised by content. */
  {
    tunnelscan_alignment *from_xml = NULL;
    snprintf(path, sizeof path, "%s/design.xml", dir);
    write_file(path, "<?xml version=\"1.0\"?>\n<LandXML xmlns=\"http://www.landxml.org/schema/LandXML-1.2\">"
                     "<Alignments><Alignment name=\"A\" staStart=\"500\"><CoordGeom><Line><Start>3400000 500000</Start>"
                     "<End>3400000 500100</End></Line></CoordGeom></Alignment></Alignments></LandXML>\n");
    CHECK_OK(tunnelscan_alignment_from_file(path, NULL, &from_xml));
    CHECK_OK(tunnelscan_alignment_range(from_xml, &s0, &s1));
    CHECK_NEAR(s0, 500.0, 1e-12);
    CHECK_NEAR(s1, 600.0, 1e-9);
    CHECK_OK(tunnelscan_alignment_frame(from_xml, 530.0, TUNNELSCAN_PLANE_NORMAL, &f));
    CHECK_NEAR(f.origin[0], 500030.0, 1e-9);
    CHECK_NEAR(f.origin[1], 3400000.0, 1e-9);
    CHECK(tunnelscan_alignment_from_file(path, "B", &bad) == TUNNELSCAN_STATUS_PARSE_ERROR);
    CHECK(bad == NULL);
    tunnelscan_alignment_free(from_xml);
  }

  /* Strided locate: records of 4 doubles (x, y, z, intensity); the second
   * point lies before the first station and cannot be located. */
  {
    const double recs[3][4] = {{10, -1, 2, 7}, {-20, 0, 0, 7}, {90, 0.5, 4, 7}};
    const float frecs[2][4] = {{10.0f, -1.0f, 2.0f, 7.0f}, {90.0f, 0.5f, 4.0f, 7.0f}};
    tunnelscan_location loc[3];
    size_t located = 0;
    CHECK_OK(tunnelscan_alignment_locate_d(a, &recs[0][0], 3, sizeof recs[0], TUNNELSCAN_PLANE_VERTICAL, loc, &located));
    CHECK(located == 2);
    CHECK_NEAR(loc[0].station, 10.0, 1e-9);
    CHECK_NEAR(loc[0].u, -1.0, 1e-9);
    CHECK(isnan(loc[1].station) && isnan(loc[1].u) && isnan(loc[1].distance));
    CHECK_NEAR(loc[2].station, 90.0, 1e-9);
    CHECK_NEAR(loc[2].v, 4.0, 1e-9);
    CHECK_OK(tunnelscan_alignment_locate_f(a, &frecs[0][0], 2, sizeof frecs[0], TUNNELSCAN_PLANE_NORMAL, loc, NULL));
    CHECK_NEAR(loc[1].station, 90.0, 1e-6);
    CHECK_NEAR(loc[1].u, 0.5, 1e-6);
    /* An empty batch is fine, with NULL arrays. */
    CHECK_OK(tunnelscan_alignment_locate_d(a, NULL, 0, 0, TUNNELSCAN_PLANE_NORMAL, NULL, &located));
    CHECK(located == 0);
  }

  /* Errors. */
  CHECK(tunnelscan_alignment_from_arrays(NULL, NULL, 0, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(last_error_has("stations"));
  {
    const double st[3] = {0.0, 50.0, 50.0}, xyz[9] = {0, 0, 0, 50, 0, 0, 100, 0, 0};
    CHECK(tunnelscan_alignment_from_arrays(st, xyz, 3, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
    CHECK(bad == NULL);
  }
  snprintf(path, sizeof path, "%s/no-such-piles.csv", dir);
  CHECK(tunnelscan_alignment_from_piles_csv(path, &bad) == TUNNELSCAN_STATUS_IO_ERROR);
  CHECK(last_error_has("no-such-piles.csv"));
  snprintf(path, sizeof path, "%s/bad-piles.csv", dir);
  write_file(path, "station,x,y,z\n0,0,0,0\n10,zero,0,0\n");
  CHECK(tunnelscan_alignment_from_piles_csv(path, &bad) == TUNNELSCAN_STATUS_PARSE_ERROR);
  CHECK(tunnelscan_alignment_from_piles_csv(NULL, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_alignment_frame(a, 150.0, TUNNELSCAN_PLANE_NORMAL, &f) == TUNNELSCAN_STATUS_OUT_OF_RANGE);
  CHECK(tunnelscan_alignment_frame(a, 10.0, 7u, &f) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("plane = 7"));
  CHECK(tunnelscan_alignment_frame(NULL, 10.0, TUNNELSCAN_PLANE_NORMAL, &f) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_alignment_range(a, NULL, &s1) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  {
    const double p[3] = {1, 2, 3};
    tunnelscan_location loc;
    CHECK(tunnelscan_alignment_locate_d(a, p, 1, 8, TUNNELSCAN_PLANE_NORMAL, &loc, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
    CHECK(last_error_has("stride 8"));
    CHECK(tunnelscan_alignment_locate_f(a, NULL, 1, 0, TUNNELSCAN_PLANE_NORMAL, &loc, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  }
  tunnelscan_alignment_free(NULL);
  tunnelscan_alignment_free(a);
}

/* A point at distance `a + e` from the arch centre (0, h), at angle `deg`
 * above the springing line, lies `e` outside the intrados. */
static void arch_point(double e, double deg, double *u, double *v) {
  const double th = deg * 3.14159265358979323846 / 180.0;
  *u = (A + e) * cos(th);
  *v = H + (A + e) * sin(th);
}

static void test_profile(const char *dir) {
  char path[1024];
  tunnelscan_profile *p = NULL, *t = NULL, *bad = NULL;
  double uv[4][2], dev[4];

  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &p));
  arch_point(0.1, 60.0, &uv[0][0], &uv[0][1]);
  arch_point(-0.25, 150.0, &uv[1][0], &uv[1][1]);
  uv[2][0] = A - 0.05; /* on the left wall's inside */
  uv[2][1] = 1.0;
  uv[3][0] = 0.3; /* under the road */
  uv[3][1] = -0.1;
  CHECK_OK(tunnelscan_profile_deviation(p, 12.0, &uv[0][0], 4, 0, dev));
  CHECK_NEAR(dev[0], 0.1, 1e-9);
  CHECK_NEAR(dev[1], -0.25, 1e-9);
  CHECK_NEAR(dev[2], -0.05, 1e-9);
  CHECK_NEAR(dev[3], 0.1, 1e-9);

  snprintf(path, sizeof path, "%s/profile.toml", dir);
  write_file(path, "kind = \"straight-wall-arch\"\nwall_height = 1.56\narch_radius = 4.2\nroad_width = 7.0\nlining_thickness = 0.2\n");
  CHECK_OK(tunnelscan_profile_from_toml(path, &t));
  CHECK_OK(tunnelscan_profile_deviation(t, 12.0, &uv[0][0], 1, 2 * sizeof(double), dev));
  CHECK_NEAR(dev[0], 0.1, 1e-9);

  /* Errors. */
  CHECK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 5.0, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(bad == NULL);
  CHECK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  snprintf(path, sizeof path, "%s/bad-profile.toml", dir);
  write_file(path, "wall_height = \"tall\"\n");
  CHECK(tunnelscan_profile_from_toml(path, &bad) != TUNNELSCAN_STATUS_OK);
  CHECK(tunnelscan_profile_from_toml(NULL, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_profile_deviation(p, 0.0, NULL, 1, 0, dev) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_profile_deviation(p, 0.0, &uv[0][0], 1, 8, dev) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_profile_deviation(NULL, 0.0, &uv[0][0], 1, 0, dev) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  tunnelscan_profile_free(NULL);
  tunnelscan_profile_free(t);
  tunnelscan_profile_free(p);
}

static void test_model(const char *dir) {
  char path[1024];
  tunnelscan_alignment *a = straight_alignment();
  tunnelscan_profile *p = NULL;
  tunnelscan_model *m = NULL, *bad = NULL;
  tunnelscan_model_info info;
  tunnelscan_unit unit;
  const double *xyz = NULL;
  const uint32_t *tri = NULL;
  size_t nv = 0, nt = 0, i;
  /* Lining cross-section: extrados region minus intrados region. */
  const double r = 4.2, d = 0.2, pi = 3.14159265358979323846;
  const double area = 2 * r * (H + d) + pi * r * r / 2 - (2 * A * H + pi * A * A / 2);
  FILE *f;

  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &p));
  CHECK_OK(tunnelscan_model_sweep(a, p, 5.0, 1e-4, &m));
  CHECK_OK(tunnelscan_model_info_get(m, &info));
  CHECK(info.units == 20);
  CHECK(info.watertight == 1);
  CHECK_NEAR(info.length, 100.0, 1e-9);
  CHECK_NEAR(info.volume, area * 100.0, area * 100.0 * 1e-3);
  CHECK_OK(tunnelscan_model_mesh(m, &xyz, &nv, &tri, &nt));
  CHECK(nv == info.vertices && nt == info.triangles);
  for (i = 0; i < 3 * nt; i++) CHECK(tri[i] < nv);
  for (i = 0; i < nv; i++) CHECK(xyz[3 * i] >= -1e-9 && xyz[3 * i] <= 100.0 + 1e-9);
  CHECK_OK(tunnelscan_model_unit(m, 3, &unit));
  CHECK(unit.index == 3);
  CHECK_NEAR(unit.start, 15.0, 1e-9);
  CHECK_NEAR(unit.end, 20.0, 1e-9);
  CHECK(unit.first_triangle + unit.triangle_count <= nt);
  snprintf(path, sizeof path, "%s/model.obj", dir);
  CHECK_OK(tunnelscan_model_write(m, path));
  f = fopen(path, "r");
  CHECK(f != NULL);
  if (f) fclose(f);

  /* Errors. */
  CHECK(tunnelscan_model_unit(m, 20, &unit) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("20"));
  CHECK(tunnelscan_model_sweep(a, p, -5.0, 1e-4, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_model_sweep(a, NULL, 5.0, 1e-4, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_model_mesh(m, &xyz, &nv, NULL, &nt) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_model_info_get(NULL, &info) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  snprintf(path, sizeof path, "%s/model.xyz", dir);
  CHECK(tunnelscan_model_write(m, path) != TUNNELSCAN_STATUS_OK);
  CHECK(tunnelscan_model_write(m, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  tunnelscan_model_free(NULL);
  tunnelscan_model_free(m);
  tunnelscan_profile_free(p);
  tunnelscan_alignment_free(a);
}

/* bim = Rz(90°) scan + (10, -5, 1): matrix rows (0 -1 0 10), (1 0 0 -5), (0 0 1 1). */
static void rot_shift(const double s[3], double b[3]) {
  b[0] = -s[1] + 10.0;
  b[1] = s[0] - 5.0;
  b[2] = s[2] + 1.0;
}

static void test_registration(void) {
  const double expect[16] = {0, -1, 0, 10, 1, 0, 0, -5, 0, 0, 1, 1, 0, 0, 0, 1};
  double scan[6][3] = {{0, 0, 0}, {100, 0, 0}, {50, 4, 6}, {20, -4, 3}, {70, 3, -1}, {90, -2, 5}};
  double bim[6][3], m[16], res[6];
  double weights[6] = {1, 2, 1, 1, 3, 1};
  size_t n = 0, ids[6], i;
  tunnelscan_registration *r = NULL, *bad = NULL;
  tunnelscan_registration_info info;

  for (i = 0; i < 6; i++) rot_shift(scan[i], bim[i]);
  CHECK_OK(tunnelscan_register_d(&scan[0][0], 0, &bim[0][0], 0, weights, 6, 0, &r));
  CHECK_OK(tunnelscan_registration_matrix(r, m));
  for (i = 0; i < 16; i++) CHECK_NEAR(m[i], expect[i], 1e-12);
  CHECK_OK(tunnelscan_registration_info_get(r, &info));
  CHECK(info.pairs == 6 && info.rejected == 0 && info.dof == 12);
  CHECK(info.rms < 1e-9 && info.sigma0 < 1e-9 && info.max_residual < 1e-9);
  CHECK_NEAR(info.det, 1.0, 1e-12);
  CHECK(info.scale == 1.0);
  CHECK(info.reflection_corrected == 0);
  CHECK_OK(tunnelscan_registration_residuals(r, res, 6, &n));
  CHECK(n == 6);
  for (i = 0; i < 6; i++) CHECK(res[i] < 1e-9);
  CHECK(tunnelscan_registration_residuals(r, res, 2, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(n == 6);
  CHECK_OK(tunnelscan_registration_rejected(r, ids, 6, &n));
  CHECK(n == 0);
  /* Apply in place: strided doubles (x, y, z, pad) and floats (PCL layout). */
  {
    double pts[2][4] = {{1, 2, 3, 42}, {-4, 0, 8, 42}};
    float fpts[1][4] = {{1.0f, 2.0f, 3.0f, 42.0f}};
    CHECK_OK(tunnelscan_registration_apply_d(r, &pts[0][0], 2, sizeof pts[0]));
    CHECK_NEAR(pts[0][0], 8.0, 1e-12);
    CHECK_NEAR(pts[0][1], -4.0, 1e-12);
    CHECK_NEAR(pts[0][2], 4.0, 1e-12);
    CHECK(pts[0][3] == 42.0 && pts[1][3] == 42.0);
    CHECK_NEAR(pts[1][0], 10.0, 1e-12);
    CHECK_NEAR(pts[1][1], -9.0, 1e-12);
    CHECK_OK(tunnelscan_registration_apply_f(r, &fpts[0][0], 1, sizeof fpts[0]));
    CHECK_NEAR(fpts[0][0], 8.0, 1e-6);
    CHECK(fpts[0][3] == 42.0f);
  }
  tunnelscan_registration_free(r);
  r = NULL;

  /* Robust: pair 3 is a 1 m blunder and is rejected; the fit is exact again. */
  bim[3][2] += 1.0;
  CHECK_OK(tunnelscan_register_d(&scan[0][0], 0, &bim[0][0], 0, NULL, 6, TUNNELSCAN_REGISTER_ROBUST, &r));
  CHECK_OK(tunnelscan_registration_rejected(r, ids, 6, &n));
  CHECK(n == 1 && ids[0] == 3);
  CHECK_OK(tunnelscan_registration_info_get(r, &info));
  CHECK(info.rejected == 1 && info.rms < 1e-9);
  CHECK_OK(tunnelscan_registration_residuals(r, res, 6, &n));
  CHECK_NEAR(res[3], 1.0, 1e-9);
  tunnelscan_registration_free(r);
  r = NULL;
  bim[3][2] -= 1.0;

  /* Scale: bim = 2 · scan recovers s = 2. */
  {
    float fs[4][4] = {{0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};
    float fb[4][4];
    for (i = 0; i < 4; i++) {
      fb[i][0] = 2 * fs[i][0];
      fb[i][1] = 2 * fs[i][1];
      fb[i][2] = 2 * fs[i][2];
      fb[i][3] = 0;
    }
    CHECK_OK(tunnelscan_register_f(&fs[0][0], sizeof fs[0], &fb[0][0], sizeof fb[0], NULL, 4, TUNNELSCAN_REGISTER_SCALE, &r));
    CHECK_OK(tunnelscan_registration_info_get(r, &info));
    CHECK_NEAR(info.scale, 2.0, 1e-12);
    tunnelscan_registration_free(r);
  }

  /* Errors. */
  CHECK(tunnelscan_register_d(&scan[0][0], 0, &bim[0][0], 0, NULL, 2, 0, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("at least 3"));
  {
    const double line[3][3] = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}};
    CHECK(tunnelscan_register_d(&line[0][0], 0, &line[0][0], 0, NULL, 3, 0, &bad) == TUNNELSCAN_STATUS_DEGENERATE);
  }
  weights[2] = -1.0;
  CHECK(tunnelscan_register_d(&scan[0][0], 0, &bim[0][0], 0, weights, 6, 0, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("weight"));
  scan[1][1] = NAN;
  CHECK(tunnelscan_register_d(&scan[0][0], 0, &bim[0][0], 0, NULL, 6, 0, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_register_d(&scan[0][0], 0, &bim[0][0], 0, NULL, 6, 4u, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("flags"));
  CHECK(tunnelscan_register_d(NULL, 0, &bim[0][0], 0, NULL, 6, 0, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_register_f(NULL, 0, NULL, 0, NULL, 3, 0, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(bad == NULL);
  CHECK(tunnelscan_registration_matrix(NULL, m) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_registration_info_get(NULL, &info) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_registration_residuals(NULL, res, 6, &n) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_registration_rejected(NULL, ids, 6, &n) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_registration_apply_d(NULL, &scan[0][0], 1, 0) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_registration_apply_f(NULL, NULL, 0, 0) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  tunnelscan_registration_free(NULL);
}

/* Pairs from CSV (file and inline text): ids name residuals and rejections. */
static void test_registration_csv(const char *dir) {
  static const char csv[] =
      "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\n"
      "portal-a,0,0,0,1,2,3\n"
      "portal-b,100,0,0,101,2,3\n"
      "vault,50,4,6,51,6,9\n"
      "wall,20,-4,3,21,-2,6\n"
      "blunder,70,3,-1,71,5,2.5\n";
  char path[1024], id[16], small[4];
  double m[16];
  size_t n = 0, ids[5];
  tunnelscan_registration *r = NULL, *bad = NULL;

  snprintf(path, sizeof path, "%s/pairs.csv", dir);
  write_file(path, csv);
  CHECK_OK(tunnelscan_register_csv(path, TUNNELSCAN_REGISTER_ROBUST, &r));
  CHECK_OK(tunnelscan_registration_matrix(r, m));
  /* bim = scan + (1, 2, 3) */
  CHECK_NEAR(m[3], 1.0, 1e-9);
  CHECK_NEAR(m[7], 2.0, 1e-9);
  CHECK_NEAR(m[11], 3.0, 1e-9);
  CHECK_OK(tunnelscan_registration_rejected(r, ids, 5, &n));
  CHECK(n == 1 && ids[0] == 4);
  CHECK_OK(tunnelscan_registration_pair_id(r, ids[0], id, sizeof id, &n));
  CHECK(strcmp(id, "blunder") == 0 && n == 7);
  CHECK(tunnelscan_registration_pair_id(r, 0, small, sizeof small, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(n == 8 && strcmp(small, "por") == 0);
  CHECK(tunnelscan_registration_pair_id(r, 5, id, sizeof id, &n) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("out of range"));
  tunnelscan_registration_free(r);
  r = NULL;

  CHECK_OK(tunnelscan_register_csv_text(csv, 0, &r));
  CHECK_OK(tunnelscan_registration_pair_id(r, 2, id, sizeof id, NULL));
  CHECK(strcmp(id, "vault") == 0);
  tunnelscan_registration_free(r);

  CHECK(tunnelscan_register_csv_text("id,scan_x\nx,1\n", 0, &bad) == TUNNELSCAN_STATUS_PARSE_ERROR);
  CHECK(last_error_has("<inline>"));
  snprintf(path, sizeof path, "%s/no-such-pairs.csv", dir);
  CHECK(tunnelscan_register_csv(path, 0, &bad) == TUNNELSCAN_STATUS_IO_ERROR);
  CHECK(last_error_has("no-such-pairs.csv"));
  CHECK(tunnelscan_register_csv(NULL, 0, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_register_csv_text(csv, 8u, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_register_csv_text(NULL, 0, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_registration_pair_id(NULL, 0, id, sizeof id, &n) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(bad == NULL);
}

static void test_deviation_and_slab(void) {
  tunnelscan_alignment *a = straight_alignment();
  tunnelscan_profile *p = NULL;
  tunnelscan_slab *slab = NULL, *bad = NULL;
  tunnelscan_point_deviation dev[4];
  tunnelscan_section_point sp[8];
  tunnelscan_slab_params params;
  const size_t *sidx = NULL;
  const tunnelscan_section_point *spts = NULL;
  size_t flagged = 99, n = 0, idx[8];
  double u, v, pts[6][3];
  float fpts[6][4];
  int i;

  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &p));

  /* Per-point deviation: 0.1 outside the vault at station 20, 0.25 inside at
   * station 20.5 (warm start from the previous point), one point past the end. */
  arch_point(0.1, 60.0, &u, &v);
  pts[0][0] = 20.0, pts[0][1] = u, pts[0][2] = v;
  arch_point(-0.25, 120.0, &u, &v);
  pts[1][0] = 20.5, pts[1][1] = u, pts[1][2] = v;
  pts[2][0] = 130.0, pts[2][1] = 0.0, pts[2][2] = 1.0;
  CHECK_OK(tunnelscan_deviation_d(a, p, &pts[0][0], 3, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, dev, &flagged));
  CHECK(flagged == 1);
  CHECK_NEAR(dev[0].station, 20.0, 1e-9);
  CHECK_NEAR(dev[0].u, pts[0][1], 1e-9);
  CHECK_NEAR(dev[0].v, pts[0][2], 1e-9);
  CHECK_NEAR(dev[0].deviation, 0.1, 1e-9);
  CHECK_NEAR(dev[1].station, 20.5, 1e-9);
  CHECK_NEAR(dev[1].deviation, -0.25, 1e-9);
  CHECK(isnan(dev[2].station) && isnan(dev[2].deviation));
  for (i = 0; i < 2; i++) {
    fpts[i][0] = (float)pts[i][0], fpts[i][1] = (float)pts[i][1], fpts[i][2] = (float)pts[i][2], fpts[i][3] = 0.0f;
  }
  CHECK_OK(tunnelscan_deviation_f(a, p, &fpts[0][0], 2, sizeof fpts[0], TUNNELSCAN_PLANE_VERTICAL, INFINITY, dev, NULL));
  CHECK_NEAR(dev[0].deviation, 0.1, 1e-5);

  /* Without a profile points are located only; max_distance flags the far ones
   * (the first point is 5.51 m from C(20), the second 5.16 m from C(20.5)). */
  CHECK_OK(tunnelscan_deviation_d(a, NULL, &pts[0][0], 3, 0, TUNNELSCAN_PLANE_NORMAL, 5.3, dev, &flagged));
  CHECK(flagged == 2);
  CHECK(isnan(dev[0].station) && isnan(dev[2].station));
  CHECK_NEAR(dev[1].station, 20.5, 1e-9);
  CHECK(isnan(dev[1].deviation));

  /* The deviator cursor, one point per call (PDAL's stream mode), equals the batch. */
  {
    tunnelscan_deviator *cur = NULL;
    tunnelscan_point_deviation one;
    CHECK_OK(tunnelscan_deviator_new(a, p, TUNNELSCAN_PLANE_NORMAL, INFINITY, &cur));
    CHECK_OK(tunnelscan_deviation_d(a, p, &pts[0][0], 3, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, dev, NULL));
    for (i = 0; i < 3; i++) {
      size_t f = 7;
      CHECK_OK(tunnelscan_deviator_run_d(cur, &pts[i][0], 1, 0, &one, &f));
      CHECK(f == (i == 2 ? 1u : 0u));
      CHECK(i == 2 ? isnan(one.station) : fabs(one.deviation - dev[i].deviation) < 1e-12);
    }
    CHECK(tunnelscan_deviator_new(a, p, TUNNELSCAN_PLANE_NORMAL, -1.0, &cur) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
    CHECK(tunnelscan_deviator_run_d(NULL, &pts[0][0], 1, 0, &one, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
    tunnelscan_deviator_free(cur);
    tunnelscan_deviator_free(NULL);
  }

  /* Slab at station 40, 0.25 m thick (|w| <= 0.125), 10 m extent. */
  arch_point(0.1, 60.0, &u, &v);
  pts[0][0] = 39.95, pts[0][1] = u, pts[0][2] = v;      /* in, w = -0.05, dev +0.1 */
  pts[1][0] = 40.15, pts[1][1] = 0.0, pts[1][2] = 1.0;  /* out: w = 0.15 > 0.125 */
  pts[2][0] = 40.0, pts[2][1] = 20.0, pts[2][2] = 0.0;  /* out: 20 m from C(s) */
  pts[3][0] = 40.125, pts[3][1] = 2.0, pts[3][2] = 3.0; /* in: on the boundary w = 0.125 */
  pts[4][0] = NAN, pts[4][1] = 0.0, pts[4][2] = 0.0;    /* out: not finite */
  pts[5][0] = 40.0, pts[5][1] = -9.0, pts[5][2] = 0.0;  /* in: 9 m, outside the lining */
  params.station = 40.0;
  params.thickness = 0.25;
  params.extent = 10.0;
  params.plane = TUNNELSCAN_PLANE_NORMAL;
  CHECK(tunnelscan_slab_extract_d(a, p, &params, &pts[0][0], 6, 0, idx, sp, 1, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(n == 3);
  CHECK(tunnelscan_slab_extract_d(a, p, &params, &pts[0][0], 6, 0, NULL, NULL, 0, &n) == TUNNELSCAN_STATUS_BUFFER_TOO_SMALL);
  CHECK(n == 3);
  CHECK_OK(tunnelscan_slab_extract_d(a, p, &params, &pts[0][0], 6, 0, idx, sp, 8, &n));
  CHECK(n == 3 && idx[0] == 0 && idx[1] == 3 && idx[2] == 5);
  CHECK_NEAR(sp[0].u, pts[0][1], 1e-9);
  CHECK_NEAR(sp[0].v, pts[0][2], 1e-9);
  CHECK_NEAR(sp[0].w, -0.05, 1e-9);
  CHECK_NEAR(sp[0].deviation, 0.1, 1e-9);
  CHECK(sp[1].w == 0.125);
  CHECK_NEAR(sp[2].deviation, 5.0, 1e-9); /* |u| = 9 against the wall at 4 */

  CHECK_OK(tunnelscan_slab_new_d(a, NULL, &params, &pts[0][0], 6, 0, &slab));
  CHECK_OK(tunnelscan_slab_get(slab, &sidx, &spts, &n));
  CHECK(n == 3 && sidx[1] == 3 && isnan(spts[0].deviation));
  CHECK_NEAR(spts[2].u, -9.0, 1e-9);
  tunnelscan_slab_free(slab);
  slab = NULL;

  for (i = 0; i < 6; i++) {
    fpts[i][0] = (float)pts[i][0], fpts[i][1] = (float)pts[i][1], fpts[i][2] = (float)pts[i][2], fpts[i][3] = 0.0f;
  }
  CHECK_OK(tunnelscan_slab_extract_f(a, p, &params, &fpts[0][0], 6, sizeof fpts[0], idx, sp, 8, &n));
  CHECK(n == 3 && idx[2] == 5);
  CHECK_OK(tunnelscan_slab_new_f(a, p, &params, &fpts[0][0], 6, sizeof fpts[0], &slab));
  CHECK_OK(tunnelscan_slab_get(slab, &sidx, &spts, &n));
  CHECK(n == 3);
  CHECK_NEAR(spts[0].deviation, 0.1, 1e-5);
  tunnelscan_slab_free(slab);
  slab = NULL;

  /* An empty slab: station 80 holds none of the points. */
  params.station = 80.0;
  CHECK_OK(tunnelscan_slab_new_d(a, p, &params, &pts[0][0], 6, 0, &slab));
  CHECK_OK(tunnelscan_slab_get(slab, &sidx, &spts, &n));
  CHECK(n == 0 && sidx == NULL && spts == NULL);
  tunnelscan_slab_free(slab);
  CHECK_OK(tunnelscan_slab_extract_d(a, p, &params, &pts[0][0], 6, 0, NULL, NULL, 0, &n));
  CHECK(n == 0);

  /* Errors. */
  params.station = 140.0;
  CHECK(tunnelscan_slab_new_d(a, p, &params, &pts[0][0], 6, 0, &bad) == TUNNELSCAN_STATUS_OUT_OF_RANGE);
  params.station = 40.0;
  params.thickness = 0.0;
  CHECK(tunnelscan_slab_new_d(a, p, &params, &pts[0][0], 6, 0, &bad) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("thickness"));
  params.thickness = 0.2;
  params.extent = NAN;
  CHECK(tunnelscan_slab_extract_d(a, p, &params, &pts[0][0], 6, 0, idx, sp, 8, &n) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(last_error_has("extent"));
  params.extent = 10.0;
  params.plane = 3u;
  CHECK(tunnelscan_slab_extract_f(a, p, &params, &fpts[0][0], 6, 0, idx, sp, 8, &n) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_slab_new_f(a, p, NULL, &fpts[0][0], 6, 0, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_slab_new_d(NULL, p, &params, &pts[0][0], 6, 0, &bad) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_slab_extract_d(a, p, &params, &pts[0][0], 6, 0, idx, sp, 8, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_slab_get(NULL, &sidx, &spts, &n) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(bad == NULL);
  CHECK(tunnelscan_deviation_d(NULL, p, &pts[0][0], 1, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, dev, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  CHECK(tunnelscan_deviation_d(a, p, &pts[0][0], 1, 0, 9u, INFINITY, dev, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_deviation_d(a, p, &pts[0][0], 1, 0, TUNNELSCAN_PLANE_NORMAL, 0.0, dev, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_deviation_d(a, p, &pts[0][0], 1, 0, TUNNELSCAN_PLANE_NORMAL, NAN, dev, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_deviation_f(a, p, &fpts[0][0], 1, 4, TUNNELSCAN_PLANE_NORMAL, INFINITY, dev, NULL) == TUNNELSCAN_STATUS_INVALID_PARAMETER);
  CHECK(tunnelscan_deviation_f(a, p, &fpts[0][0], 1, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, NULL, NULL) == TUNNELSCAN_STATUS_NULL_ARGUMENT);
  tunnelscan_slab_free(NULL);
  tunnelscan_profile_free(p);
  tunnelscan_alignment_free(a);
}

int main(int argc, char **argv) {
  const char *dir = argc > 1 ? argv[1] : ".";
  test_version_and_errors();
  test_alignment(dir);
  test_profile(dir);
  test_model(dir);
  test_registration();
  test_registration_csv(dir);
  test_deviation_and_slab();
  if (check_failures) {
    fprintf(stderr, "%d check(s) failed\n", check_failures);
    return 1;
  }
  printf("test_abi: all checks passed\n");
  return 0;
}
