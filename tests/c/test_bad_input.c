/* Bad input through the C ABI (issue 14), one table row per case: NULL
 * pointers, NaN and infinite values, empty arrays, absurd sizes, bad files.
 * Every row must return its status (never crash or abort the host), leave a
 * last-error message that names the offending argument or file, and leave no
 * handle behind (the ASan build checks leaks and stray accesses).
 *
 * Absurd sizes are counts whose arrays could not exist (more than PTRDIFF_MAX
 * bytes): the library refuses them before reading. A count that could exist
 * but is larger than the caller's array is the caller's lie and cannot be
 * detected; it is not tested.
 *
 * usage: test_bad_input <scratch directory> */
#include "check.h"

#include <stdint.h>

static char dir[900];
static tunnelscan_alignment *line;  /* straight, stations 0..100 along +x */
static tunnelscan_profile *arch;    /* the paper's arch */
static tunnelscan_registration *reg; /* a pure shift, four pairs */
static const double pts[4][3] = {{10, 0, 1}, {20, 1, 2}, {30, -1, 3}, {40, 0, 5}};

static const char *scratch(const char *name, const char *text, size_t len) {
  static char path[1024];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  if (text) {
    FILE *f = fopen(path, "wb");
    if (!f) {
      fprintf(stderr, "cannot write %s\n", path);
      exit(2);
    }
    fwrite(text, 1, len, f);
    fclose(f);
  }
  return path;
}
#define FILE_OF(name, text) scratch(name, text, sizeof(text) - 1)

/* Each case returns the status of its call; handles it receives are freed by
 * the case itself (none should be made). */
typedef tunnelscan_status (*bad_call)(void);
typedef struct {
  const char *name;
  bad_call call;
  tunnelscan_status want;
  const char *needle; /* the message must contain it */
} bad_case;

#define CASE(fn, status, needle) {#fn, fn, TUNNELSCAN_STATUS_##status, needle}

static tunnelscan_status alignment_result(tunnelscan_status s, tunnelscan_alignment *a) {
  if (a) {
    fprintf(stderr, "a handle was made on failure\n");
    tunnelscan_alignment_free(a);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}

/* --- alignments --- */
static tunnelscan_status piles_null_path(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv(NULL, &a), a);
}
static tunnelscan_status piles_null_out(void) {
  return tunnelscan_alignment_from_piles_csv(FILE_OF("ok.csv", "station,x,y,z\n0,0,0,0\n100,100,0,0\n"), NULL);
}
static tunnelscan_status piles_missing_file(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv(scratch("no-such-piles.csv", NULL, 0), &a), a);
}
static tunnelscan_status piles_garbage(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv(FILE_OF("garbage.csv", "\x7f" "ELF\x01\x02\x00\xff\xfe"), &a), a);
}
static tunnelscan_status piles_nan(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv(FILE_OF("nan.csv", "station,x,y,z\n0,0,0,0\n50,NaN,0,0\n100,100,0,0\n"), &a), a);
}
static tunnelscan_status piles_empty_file(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv(FILE_OF("empty.csv", ""), &a), a);
}
static tunnelscan_status piles_station_span_absurd(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv(FILE_OF("span.csv", "station,x,y,z\n0,0,0,0\n1e12,100,0,0\n"), &a), a);
}
static tunnelscan_status piles_not_utf8_path(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_piles_csv("\xff\xfe.csv", &a), a);
}
static tunnelscan_status design_file_garbage(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_file(FILE_OF("design.xml", "<?xml version=\"1.0\"?><LandXML><Alignments><Alignment"), NULL, &a), a);
}
static tunnelscan_status design_file_directory(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_file(dir, NULL, &a), a);
}
static tunnelscan_status arrays_null_stations(void) {
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(NULL, &pts[0][0], 2, &a), a);
}
static tunnelscan_status arrays_null_xyz(void) {
  const double s[2] = {0, 100};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, NULL, 2, &a), a);
}
static tunnelscan_status arrays_empty(void) {
  const double s[1] = {0};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, &pts[0][0], 0, &a), a);
}
static tunnelscan_status arrays_one_pile(void) {
  const double s[1] = {0};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, &pts[0][0], 1, &a), a);
}
static tunnelscan_status arrays_nan_station(void) {
  const double s[2] = {0, NAN};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, &pts[0][0], 2, &a), a);
}
static tunnelscan_status arrays_decreasing(void) {
  const double s[2] = {100, 0};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, &pts[0][0], 2, &a), a);
}
static tunnelscan_status arrays_huge_coordinate(void) {
  const double s[2] = {0, 100}, xyz[6] = {0, 0, 0, 1e308, 0, 0};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, xyz, 2, &a), a);
}
static tunnelscan_status arrays_absurd_count(void) {
  const double s[2] = {0, 100};
  tunnelscan_alignment *a = NULL;
  return alignment_result(tunnelscan_alignment_from_arrays(s, &pts[0][0], SIZE_MAX, &a), a);
}
static tunnelscan_status range_null_alignment(void) {
  double s0, s1;
  return tunnelscan_alignment_range(NULL, &s0, &s1);
}
static tunnelscan_status range_null_out(void) {
  double s0;
  return tunnelscan_alignment_range(line, &s0, NULL);
}
/* A pointer one byte past an aligned one (made through an integer, which is
 * implementation-defined, not a misaligned cast). */
static void *misaligned(void *p) { return (void *)((uintptr_t)p + 1); }
static tunnelscan_status range_misaligned_out(void) {
  double s[3];
  return tunnelscan_alignment_range(line, (double *)misaligned(s), &s[2]);
}
static tunnelscan_status frame_nan_station(void) {
  tunnelscan_frame f;
  return tunnelscan_alignment_frame(line, NAN, TUNNELSCAN_PLANE_NORMAL, &f);
}
static tunnelscan_status frame_station_outside(void) {
  tunnelscan_frame f;
  return tunnelscan_alignment_frame(line, 1e6, TUNNELSCAN_PLANE_NORMAL, &f);
}
static tunnelscan_status frame_bad_plane(void) {
  tunnelscan_frame f;
  return tunnelscan_alignment_frame(line, 10, 77, &f);
}
static tunnelscan_status locate_null_points(void) {
  tunnelscan_location loc[4];
  return tunnelscan_alignment_locate_d(line, NULL, 4, 0, TUNNELSCAN_PLANE_NORMAL, loc, NULL);
}
static tunnelscan_status locate_null_out(void) {
  return tunnelscan_alignment_locate_d(line, &pts[0][0], 4, 0, TUNNELSCAN_PLANE_NORMAL, NULL, NULL);
}
static tunnelscan_status locate_short_stride(void) {
  tunnelscan_location loc[4];
  return tunnelscan_alignment_locate_d(line, &pts[0][0], 4, 8, TUNNELSCAN_PLANE_NORMAL, loc, NULL);
}
static tunnelscan_status locate_absurd_count(void) {
  tunnelscan_location loc[4];
  return tunnelscan_alignment_locate_d(line, &pts[0][0], SIZE_MAX / 8, 0, TUNNELSCAN_PLANE_NORMAL, loc, NULL);
}
static tunnelscan_status locate_absurd_stride(void) {
  tunnelscan_location loc[4];
  return tunnelscan_alignment_locate_f(line, (const float *)&pts[0][0], 4, SIZE_MAX / 2, TUNNELSCAN_PLANE_NORMAL, loc, NULL);
}

/* --- profiles and models --- */
static tunnelscan_status profile_result(tunnelscan_status s, tunnelscan_profile *p) {
  if (p) {
    fprintf(stderr, "a handle was made on failure\n");
    tunnelscan_profile_free(p);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}
static tunnelscan_status toml_missing(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_from_toml(scratch("no-such-profile.toml", NULL, 0), &p), p);
}
static tunnelscan_status toml_garbage(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_from_toml(FILE_OF("bad.toml", "kind = [[[\n"), &p), p);
}
static tunnelscan_status toml_absurd_radius(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_from_toml(FILE_OF("huge.toml", "kind = \"straight-wall-arch\"\narch_radius = 1e300\n"), &p), p);
}
static tunnelscan_status toml_null_path(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_from_toml(NULL, &p), p);
}
static tunnelscan_status arch_nan(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_new_arch(NAN, 4.2, 7.0, 0.2, &p), p);
}
static tunnelscan_status arch_negative_thickness(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, -0.2, &p), p);
}
static tunnelscan_status arch_infinite_radius(void) {
  tunnelscan_profile *p = NULL;
  return profile_result(tunnelscan_profile_new_arch(1.56, INFINITY, 7.0, 0.2, &p), p);
}
static tunnelscan_status arch_null_out(void) {
  return tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, NULL);
}
static tunnelscan_status deviation_of_profile_nan_station(void) {
  const double uv[2] = {0, 5};
  double d;
  return tunnelscan_profile_deviation(arch, NAN, uv, 1, 0, &d);
}
static tunnelscan_status deviation_of_profile_null_out(void) {
  const double uv[2] = {0, 5};
  return tunnelscan_profile_deviation(arch, 10, uv, 1, 0, NULL);
}
static tunnelscan_status deviation_of_profile_misaligned_uv(void) {
  double uv[3] = {0, 5, 0}, d;
  return tunnelscan_profile_deviation(arch, 10, (const double *)misaligned(uv), 1, 0, &d);
}
static tunnelscan_status deviation_of_profile_short_stride(void) {
  const double uv[4] = {0, 5, 0, 6};
  double d[2];
  return tunnelscan_profile_deviation(arch, 10, uv, 2, 8, d);
}
static tunnelscan_status model_result(tunnelscan_status s, tunnelscan_model *m) {
  if (m) {
    fprintf(stderr, "a handle was made on failure\n");
    tunnelscan_model_free(m);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}
static tunnelscan_status sweep_tiny_units(void) {
  tunnelscan_model *m = NULL;
  return model_result(tunnelscan_model_sweep(line, arch, 1e-12, 0.01, &m), m);
}
static tunnelscan_status sweep_nan_unit(void) {
  tunnelscan_model *m = NULL;
  return model_result(tunnelscan_model_sweep(line, arch, NAN, 0.01, &m), m);
}
static tunnelscan_status sweep_zero_tolerance(void) {
  tunnelscan_model *m = NULL;
  return model_result(tunnelscan_model_sweep(line, arch, 5.0, 0.0, &m), m);
}
static tunnelscan_status sweep_null_profile(void) {
  tunnelscan_model *m = NULL;
  return model_result(tunnelscan_model_sweep(line, NULL, 5.0, 0.01, &m), m);
}
static tunnelscan_status model_write_into_missing_directory(void) {
  tunnelscan_model *m = NULL;
  tunnelscan_status s;
  if (tunnelscan_model_sweep(line, arch, 10.0, 0.05, &m) != TUNNELSCAN_STATUS_OK) return TUNNELSCAN_STATUS_OK;
  s = tunnelscan_model_write(m, scratch("no/such/dir/model.obj", NULL, 0));
  tunnelscan_model_free(m);
  return s;
}
static tunnelscan_status model_write_unknown_extension(void) {
  tunnelscan_model *m = NULL;
  tunnelscan_status s;
  if (tunnelscan_model_sweep(line, arch, 10.0, 0.05, &m) != TUNNELSCAN_STATUS_OK) return TUNNELSCAN_STATUS_OK;
  s = tunnelscan_model_write(m, scratch("model.xyz", NULL, 0));
  tunnelscan_model_free(m);
  return s;
}
static tunnelscan_status model_unit_out_of_range(void) {
  tunnelscan_model *m = NULL;
  tunnelscan_unit u;
  tunnelscan_status s;
  if (tunnelscan_model_sweep(line, arch, 10.0, 0.05, &m) != TUNNELSCAN_STATUS_OK) return TUNNELSCAN_STATUS_OK;
  s = tunnelscan_model_unit(m, SIZE_MAX, &u);
  tunnelscan_model_free(m);
  return s;
}

/* --- registration --- */
static tunnelscan_status registration_result(tunnelscan_status s, tunnelscan_registration *r) {
  if (r) {
    fprintf(stderr, "a handle was made on failure\n");
    tunnelscan_registration_free(r);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}
static tunnelscan_status pairs_missing_file(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_csv(scratch("no-such-pairs.csv", NULL, 0), 0, &r), r);
}
static tunnelscan_status pairs_text_null(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_csv_text(NULL, 0, &r), r);
}
static tunnelscan_status pairs_text_empty(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_csv_text("", 0, &r), r);
}
static tunnelscan_status pairs_text_extra_field(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_csv_text(
      "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,10,0,0\nC,0,10,0,0,10,0\nD,0,0,1,5,0,0,1\n", 0, &r), r);
}
static tunnelscan_status pairs_text_nan(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_csv_text(
      "id,scan_x,scan_y,scan_z,bim_x,bim_y,bim_z\nA,0,0,0,0,0,0\nB,10,0,0,10,0,0\nC,0,10,0,NaN,10,0\n", 0, &r), r);
}
static tunnelscan_status pairs_bad_flags(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_d(&pts[0][0], 0, &pts[0][0], 0, NULL, 4, 0x80, &r), r);
}
static tunnelscan_status pairs_too_few(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_d(&pts[0][0], 0, &pts[0][0], 0, NULL, 2, 0, &r), r);
}
static tunnelscan_status pairs_none(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_d(NULL, 0, NULL, 0, NULL, 0, 0, &r), r);
}
static tunnelscan_status pairs_collinear(void) {
  const double s[3][3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_d(&s[0][0], 0, &s[0][0], 0, NULL, 3, 0, &r), r);
}
static tunnelscan_status pairs_nan_weight(void) {
  const double w[4] = {1, NAN, 1, 1};
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_d(&pts[0][0], 0, &pts[0][0], 0, w, 4, 0, &r), r);
}
static tunnelscan_status pairs_absurd_count(void) {
  tunnelscan_registration *r = NULL;
  return registration_result(tunnelscan_register_d(&pts[0][0], 0, &pts[0][0], 0, NULL, SIZE_MAX / 4, 0, &r), r);
}
static tunnelscan_status pairs_null_out(void) {
  return tunnelscan_register_d(&pts[0][0], 0, &pts[0][0], 0, NULL, 4, 0, NULL);
}
static tunnelscan_status pair_id_out_of_range(void) {
  char id[16];
  return tunnelscan_registration_pair_id(reg, 99, id, sizeof id, NULL);
}
static tunnelscan_status residuals_short_buffer(void) {
  double r[1];
  size_t n = 0;
  return tunnelscan_registration_residuals(reg, r, 1, &n);
}
static tunnelscan_status matrix_null_registration(void) {
  double m[16];
  return tunnelscan_registration_matrix(NULL, m);
}
static tunnelscan_status apply_absurd_count(void) {
  double p[3] = {1, 2, 3};
  return tunnelscan_registration_apply_d(reg, p, SIZE_MAX, 0);
}

/* --- deviation, deviator, cutter, slab --- */
static tunnelscan_status deviation_zero_max_distance(void) {
  tunnelscan_point_deviation d[4];
  return tunnelscan_deviation_d(line, arch, &pts[0][0], 4, 0, TUNNELSCAN_PLANE_NORMAL, 0.0, d, NULL);
}
static tunnelscan_status deviation_nan_max_distance(void) {
  tunnelscan_point_deviation d[4];
  return tunnelscan_deviation_d(line, arch, &pts[0][0], 4, 0, TUNNELSCAN_PLANE_NORMAL, NAN, d, NULL);
}
static tunnelscan_status deviation_null_alignment(void) {
  tunnelscan_point_deviation d[4];
  return tunnelscan_deviation_d(NULL, arch, &pts[0][0], 4, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, d, NULL);
}
static tunnelscan_status deviation_absurd_count(void) {
  tunnelscan_point_deviation d[4];
  return tunnelscan_deviation_f(line, arch, (const float *)&pts[0][0], SIZE_MAX / 12 + 1, 0, TUNNELSCAN_PLANE_NORMAL, INFINITY, d, NULL);
}
static tunnelscan_status deviator_null_alignment(void) {
  tunnelscan_deviator *d = NULL;
  tunnelscan_status s = tunnelscan_deviator_new(NULL, arch, TUNNELSCAN_PLANE_NORMAL, INFINITY, &d);
  if (d) {
    tunnelscan_deviator_free(d);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}
static tunnelscan_status cutter_result(tunnelscan_status s, tunnelscan_cutter *c) {
  if (c) {
    fprintf(stderr, "a handle was made on failure\n");
    tunnelscan_cutter_free(c);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}
static tunnelscan_status cutter_null_list(void) {
  tunnelscan_cutter *c = NULL;
  return cutter_result(tunnelscan_cutter_new(line, arch, NULL, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c), c);
}
static tunnelscan_status cutter_absurd_station_count(void) {
  const double at[1] = {10};
  tunnelscan_station_list list = {at, SIZE_MAX, 0, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  return cutter_result(tunnelscan_cutter_new(line, arch, &list, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c), c);
}
static tunnelscan_status cutter_null_stations(void) {
  tunnelscan_station_list list = {NULL, 3, 0, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  return cutter_result(tunnelscan_cutter_new(line, arch, &list, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c), c);
}
static tunnelscan_status cutter_tiny_grid(void) {
  tunnelscan_station_list list = {NULL, 0, 1e-9, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  return cutter_result(tunnelscan_cutter_new(line, arch, &list, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c), c);
}
static tunnelscan_status cutter_nan_station(void) {
  const double at[2] = {10, NAN};
  tunnelscan_station_list list = {at, 2, 0, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  return cutter_result(tunnelscan_cutter_new(line, arch, &list, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c), c);
}
/* Scan files: one section at station 50 of `line`. */
static tunnelscan_status scan_file_call(const char *path, size_t capacity) {
  const double at[1] = {50};
  tunnelscan_station_list list = {at, 1, 0, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  tunnelscan_slab *slabs[1] = {NULL};
  tunnelscan_status s = tunnelscan_cutter_new(line, arch, &list, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c);
  if (s != TUNNELSCAN_STATUS_OK) return TUNNELSCAN_STATUS_OK;
  s = tunnelscan_cutter_scan_file(c, path, slabs, capacity, NULL);
  tunnelscan_cutter_free(c);
  if (slabs[0]) {
    fprintf(stderr, "a slab was made on failure\n");
    tunnelscan_slab_free(slabs[0]);
    return TUNNELSCAN_STATUS_OK;
  }
  return s;
}
static tunnelscan_status scan_file_null_path(void) { return scan_file_call(NULL, 1); }
static tunnelscan_status scan_file_missing(void) { return scan_file_call(scratch("no-such-scan.las", NULL, 0), 1); }
static tunnelscan_status scan_file_not_a_cloud(void) { return scan_file_call(FILE_OF("not-a-scan.las", "not a point cloud\n"), 1); }
static tunnelscan_status scan_file_empty(void) { return scan_file_call(FILE_OF("empty-scan.laz", ""), 1); }
static tunnelscan_status scan_file_no_room(void) { return scan_file_call(FILE_OF("not-read.las", "x"), 0); }
static tunnelscan_status scan_file_null_slabs(void) {
  tunnelscan_slab **none = NULL;
  const double at[1] = {50};
  tunnelscan_station_list list = {at, 1, 0, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  tunnelscan_status s = tunnelscan_cutter_new(line, arch, &list, 0.1, 50, TUNNELSCAN_PLANE_NORMAL, &c);
  if (s != TUNNELSCAN_STATUS_OK) return TUNNELSCAN_STATUS_OK;
  s = tunnelscan_cutter_scan_file(c, FILE_OF("unused.las", "x"), none, 1, NULL);
  tunnelscan_cutter_free(c);
  return s;
}
static tunnelscan_status scan_file_null_cutter(void) {
  tunnelscan_slab *slabs[1] = {NULL};
  return tunnelscan_cutter_scan_file(NULL, FILE_OF("unused.las", "x"), slabs, 1, NULL);
}
static tunnelscan_status cutter_nan_thickness(void) {
  const double at[1] = {10};
  tunnelscan_station_list list = {at, 1, 0, NAN, NAN};
  tunnelscan_cutter *c = NULL;
  return cutter_result(tunnelscan_cutter_new(line, arch, &list, NAN, 50, TUNNELSCAN_PLANE_NORMAL, &c), c);
}
static tunnelscan_status slab_zero_thickness(void) {
  tunnelscan_slab_params p = {50, 0.0, 50, TUNNELSCAN_PLANE_NORMAL};
  size_t idx[4], n = 0;
  tunnelscan_section_point sp[4];
  return tunnelscan_slab_extract_d(line, arch, &p, &pts[0][0], 4, 0, idx, sp, 4, &n);
}
static tunnelscan_status slab_station_outside(void) {
  tunnelscan_slab_params p = {-5, 0.1, 50, TUNNELSCAN_PLANE_NORMAL};
  size_t idx[4], n = 0;
  tunnelscan_section_point sp[4];
  return tunnelscan_slab_extract_d(line, arch, &p, &pts[0][0], 4, 0, idx, sp, 4, &n);
}
static tunnelscan_status slab_null_params(void) {
  size_t idx[4], n = 0;
  tunnelscan_section_point sp[4];
  return tunnelscan_slab_extract_d(line, arch, NULL, &pts[0][0], 4, 0, idx, sp, 4, &n);
}
static tunnelscan_status slab_new_absurd_count(void) {
  tunnelscan_slab_params p = {50, 0.1, 50, TUNNELSCAN_PLANE_NORMAL};
  tunnelscan_slab *s = NULL;
  tunnelscan_status st = tunnelscan_slab_new_d(line, arch, &p, &pts[0][0], SIZE_MAX, 24, &s);
  if (s) {
    tunnelscan_slab_free(s);
    return TUNNELSCAN_STATUS_OK;
  }
  return st;
}
static const bad_case cases[] = {
    CASE(piles_null_path, NULL_ARGUMENT, "path"),
    CASE(piles_null_out, NULL_ARGUMENT, "out"),
    CASE(piles_missing_file, IO_ERROR, "no-such-piles.csv"),
    CASE(piles_garbage, PARSE_ERROR, "garbage.csv"),
    CASE(piles_nan, PARSE_ERROR, "nan.csv"),
    CASE(piles_empty_file, PARSE_ERROR, "empty.csv"),
    CASE(piles_station_span_absurd, PARSE_ERROR, "1e12"),
    CASE(piles_not_utf8_path, INVALID_PARAMETER, "path"),
    CASE(design_file_garbage, PARSE_ERROR, "design.xml"),
    CASE(design_file_directory, IO_ERROR, "directory"),
    CASE(arrays_null_stations, NULL_ARGUMENT, "stations"),
    CASE(arrays_null_xyz, NULL_ARGUMENT, "xyz"),
    CASE(arrays_empty, INVALID_PARAMETER, "pile"),
    CASE(arrays_one_pile, INVALID_PARAMETER, "pile"),
    CASE(arrays_nan_station, INVALID_PARAMETER, "pile 2"),
    CASE(arrays_decreasing, INVALID_PARAMETER, "station"),
    CASE(arrays_huge_coordinate, INVALID_PARAMETER, "1e308"),
    CASE(arrays_absurd_count, INVALID_PARAMETER, "xyz"),
    CASE(range_null_alignment, NULL_ARGUMENT, "alignment"),
    CASE(range_null_out, NULL_ARGUMENT, "out"),
    CASE(range_misaligned_out, INVALID_PARAMETER, "out_start"),
    CASE(frame_nan_station, OUT_OF_RANGE, "station NaN"),
    CASE(frame_station_outside, OUT_OF_RANGE, "station"),
    CASE(frame_bad_plane, INVALID_PARAMETER, "plane"),
    CASE(locate_null_points, NULL_ARGUMENT, "xyz"),
    CASE(locate_null_out, NULL_ARGUMENT, "out"),
    CASE(locate_short_stride, INVALID_PARAMETER, "stride"),
    CASE(locate_absurd_count, INVALID_PARAMETER, "xyz"),
    CASE(locate_absurd_stride, INVALID_PARAMETER, "xyz"),
    CASE(toml_missing, IO_ERROR, "no-such-profile.toml"),
    CASE(toml_garbage, PARSE_ERROR, "bad.toml"),
    CASE(toml_absurd_radius, PARSE_ERROR, "arch_radius"),
    CASE(toml_null_path, NULL_ARGUMENT, "path"),
    CASE(arch_nan, INVALID_PARAMETER, "NaN"),
    CASE(arch_negative_thickness, INVALID_PARAMETER, "-0.2"),
    CASE(arch_infinite_radius, INVALID_PARAMETER, "inf"),
    CASE(arch_null_out, NULL_ARGUMENT, "out"),
    CASE(deviation_of_profile_nan_station, INVALID_PARAMETER, "station"),
    CASE(deviation_of_profile_null_out, NULL_ARGUMENT, "out"),
    CASE(deviation_of_profile_misaligned_uv, INVALID_PARAMETER, "uv"),
    CASE(deviation_of_profile_short_stride, INVALID_PARAMETER, "stride 8 of `uv`"),
    CASE(sweep_tiny_units, INVALID_PARAMETER, "unit_length"),
    CASE(sweep_nan_unit, INVALID_PARAMETER, "unit_length"),
    CASE(sweep_zero_tolerance, INVALID_PARAMETER, "tolerance"),
    CASE(sweep_null_profile, NULL_ARGUMENT, "profile"),
    CASE(model_write_into_missing_directory, IO_ERROR, "model.obj"),
    CASE(model_write_unknown_extension, INVALID_PARAMETER, "model.xyz"),
    CASE(model_unit_out_of_range, INVALID_PARAMETER, "unit"),
    CASE(pairs_missing_file, IO_ERROR, "no-such-pairs.csv"),
    CASE(pairs_text_null, NULL_ARGUMENT, "text"),
    CASE(pairs_text_empty, PARSE_ERROR, "<inline>"),
    CASE(pairs_text_extra_field, PARSE_ERROR, "<inline>"),
    CASE(pairs_text_nan, PARSE_ERROR, "<inline>"),
    CASE(pairs_bad_flags, INVALID_PARAMETER, "flags"),
    CASE(pairs_too_few, INVALID_PARAMETER, "3"),
    CASE(pairs_none, INVALID_PARAMETER, "pairs"),
    CASE(pairs_collinear, DEGENERATE, "collinear"),
    CASE(pairs_nan_weight, INVALID_PARAMETER, "weight"),
    CASE(pairs_absurd_count, INVALID_PARAMETER, "scan"),
    CASE(pairs_null_out, NULL_ARGUMENT, "out"),
    CASE(pair_id_out_of_range, INVALID_PARAMETER, "99"),
    CASE(residuals_short_buffer, BUFFER_TOO_SMALL, "4"),
    CASE(matrix_null_registration, NULL_ARGUMENT, "registration"),
    CASE(apply_absurd_count, INVALID_PARAMETER, "xyz"),
    CASE(deviation_zero_max_distance, INVALID_PARAMETER, "max_distance"),
    CASE(deviation_nan_max_distance, INVALID_PARAMETER, "max_distance"),
    CASE(deviation_null_alignment, NULL_ARGUMENT, "alignment"),
    CASE(deviation_absurd_count, INVALID_PARAMETER, "xyz"),
    CASE(deviator_null_alignment, NULL_ARGUMENT, "alignment"),
    CASE(cutter_null_list, NULL_ARGUMENT, "list"),
    CASE(cutter_absurd_station_count, INVALID_PARAMETER, "list.at"),
    CASE(cutter_null_stations, NULL_ARGUMENT, "list.at"),
    CASE(cutter_tiny_grid, INVALID_PARAMETER, "every"),
    CASE(cutter_nan_station, INVALID_PARAMETER, "NaN"),
    CASE(cutter_nan_thickness, INVALID_PARAMETER, "thickness"),
    CASE(scan_file_null_path, NULL_ARGUMENT, "path"),
    CASE(scan_file_missing, IO_ERROR, "no-such-scan.las"),
    CASE(scan_file_not_a_cloud, PARSE_ERROR, "not-a-scan.las"),
    CASE(scan_file_empty, PARSE_ERROR, "empty-scan.laz"),
    CASE(scan_file_no_room, INVALID_PARAMETER, "out_slabs"),
    CASE(scan_file_null_slabs, NULL_ARGUMENT, "out_slabs"),
    CASE(scan_file_null_cutter, NULL_ARGUMENT, "cutter"),
    CASE(slab_zero_thickness, INVALID_PARAMETER, "thickness"),
    CASE(slab_station_outside, OUT_OF_RANGE, "-5"),
    CASE(slab_null_params, NULL_ARGUMENT, "params"),
    CASE(slab_new_absurd_count, INVALID_PARAMETER, "xyz"),
};

int main(int argc, char **argv) {
  const double s[3] = {0, 50, 100}, xyz[9] = {0, 0, 0, 50, 0, 0, 100, 0, 0};
  double shifted[4][3];
  size_t i, failures = 0;
  if (argc < 2) {
    fprintf(stderr, "usage: %s <scratch directory>\n", argv[0]);
    return 2;
  }
  snprintf(dir, sizeof dir, "%s", argv[1]);
  CHECK_OK(tunnelscan_alignment_from_arrays(s, xyz, 3, &line));
  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &arch));
  for (i = 0; i < 4; i++) {
    shifted[i][0] = pts[i][0] + 1, shifted[i][1] = pts[i][1] - 2, shifted[i][2] = pts[i][2] + 3;
  }
  CHECK_OK(tunnelscan_register_d(&pts[0][0], 0, &shifted[0][0], 0, NULL, 4, 0, &reg));
  if (check_failures) return 1;

  for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    const bad_case *c = &cases[i];
    char msg[1024];
    tunnelscan_status got = c->call();
    tunnelscan_last_error(msg, sizeof msg, NULL);
    if (got != c->want || !last_error_has(c->needle)) {
      fprintf(stderr, "FAIL %-36s status %d (want %d), message: %s (want it to name '%s')\n", c->name, (int)got, (int)c->want, msg,
              c->needle);
      failures++;
    } else {
      printf("ok   %-36s %d: %s\n", c->name, (int)got, msg);
    }
  }
  {
    /* The message buffer itself: a length with no buffer is refused. */
    size_t n = 0;
    if (tunnelscan_last_error(NULL, 64, &n) == TUNNELSCAN_STATUS_OK) {
      fprintf(stderr, "FAIL last_error(NULL, 64) returned OK\n");
      failures++;
    }
  }
  tunnelscan_registration_free(reg);
  tunnelscan_profile_free(arch);
  tunnelscan_alignment_free(line);
  printf("%zu of %zu bad-input cases as expected\n", sizeof cases / sizeof cases[0] - failures, sizeof cases / sizeof cases[0]);
  return failures || check_failures ? 1 : 0;
}
