/* Sections cut from scan files through the C ABI (tunnelscan_cutter_scan_file,
 * issue 15) against the in-memory routing of the same points
 * (tunnelscan_cutter_route_d), which reads no file.
 *
 * Data (tests/data/copc, written by tests/copc.rs, the_c_abi_test_files): a
 * simulated 100 m tunnel as uncompressed LAS 1.2 (this test decodes its
 * records itself: X, Y, Z integers at the start of each record, times the
 * header's scale plus its offset) and the same points as COPC written by
 * copc-rs (small octree nodes, another record order).
 *   - LAS: each slab holds exactly the routed points, same indices and
 *     coordinates, and every record is decoded;
 *   - COPC: each slab holds the same points (as sets of u, v, w: the record
 *     orders differ), and fewer records than the file holds are decoded.
 *
 * usage: test_scan_file <tests/data/copc directory> */
#define _POSIX_C_SOURCE 200809L /* mkstemp */
#include "check.h"

#include <stdint.h>
#include <unistd.h>

#define SECTIONS 3

static char path_buf[1024];
static const char *in_dir(const char *dir, const char *name) {
  snprintf(path_buf, sizeof path_buf, "%s/%s", dir, name);
  return path_buf;
}

static uint32_t u32_at(const unsigned char *b) { return (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24; }
static uint16_t u16_at(const unsigned char *b) { return (uint16_t)(b[0] | b[1] << 8); }
static double f64_at(const unsigned char *b) {
  double d;
  memcpy(&d, b, 8); /* little-endian host assumed, as the LAS file is */
  return d;
}

/* The points of an uncompressed LAS 1.2 file, x y z packed; NULL on failure. */
static double *read_las(const char *path, size_t *count) {
  unsigned char header[227];
  FILE *f = fopen(path, "rb");
  double *xyz = NULL;
  size_t i;
  if (!f || fread(header, 1, sizeof header, f) != sizeof header) {
    fprintf(stderr, "cannot read %s\n", path);
    if (f) fclose(f);
    return NULL;
  }
  {
    uint32_t first = u32_at(header + 96), n = u32_at(header + 107);
    uint16_t len = u16_at(header + 105);
    unsigned char *rec = malloc(len);
    xyz = malloc(sizeof(double) * 3 * (n ? n : 1));
    fseek(f, (long)first, SEEK_SET);
    for (i = 0; i < n; i++) {
      int a;
      if (fread(rec, 1, len, f) != len) {
        fprintf(stderr, "%s: short record %zu\n", path, i);
        free(xyz), free(rec), fclose(f);
        return NULL;
      }
      for (a = 0; a < 3; a++) {
        int32_t v = (int32_t)u32_at(rec + 4 * a);
        xyz[3 * i + a] = (double)v * f64_at(header + 131 + 8 * a) + f64_at(header + 155 + 8 * a);
      }
    }
    free(rec);
    *count = n;
  }
  fclose(f);
  return xyz;
}

static int by_uvw(const void *a, const void *b) {
  const tunnelscan_section_point *p = a, *q = b;
  if (p->u != q->u) return p->u < q->u ? -1 : 1;
  if (p->v != q->v) return p->v < q->v ? -1 : 1;
  if (p->w != q->w) return p->w < q->w ? -1 : 1;
  return 0;
}

/* The points of a slab sorted by (u, v, w), caller-freed. */
static tunnelscan_section_point *sorted_points(const tunnelscan_slab *slab, size_t *n) {
  const size_t *idx = NULL;
  const tunnelscan_section_point *pts = NULL;
  tunnelscan_section_point *copy;
  CHECK_OK(tunnelscan_slab_get(slab, &idx, &pts, n));
  copy = malloc(sizeof *copy * (*n ? *n : 1));
  if (*n) memcpy(copy, pts, sizeof *copy * *n);
  qsort(copy, *n, sizeof *copy, by_uvw);
  return copy;
}

int main(int argc, char **argv) {
  tunnelscan_alignment *a = NULL;
  tunnelscan_profile *arch = NULL;
  tunnelscan_cutter *cutter = NULL;
  tunnelscan_slab *las[SECTIONS] = {0}, *copc[SECTIONS] = {0};
  const double at[SECTIONS] = {25.3, 50.2, 75.4};
  tunnelscan_station_list list = {at, SECTIONS, 0, NAN, NAN};
  size_t n = 0, i, k, routed_total = 0;
  uint64_t decoded_las = 0, decoded_copc = 0;
  double *xyz;
  int64_t *section;
  tunnelscan_section_point *routed;
  if (argc < 2) {
    fprintf(stderr, "usage: %s <tests/data/copc directory>\n", argv[0]);
    return 2;
  }
  xyz = read_las(in_dir(argv[1], "tunnel.las"), &n);
  if (!xyz) return 2;
  CHECK_OK(tunnelscan_alignment_from_piles_csv(in_dir(argv[1], "piles.csv"), &a));
  CHECK_OK(tunnelscan_profile_new_arch(1.56, 4.2, 7.0, 0.2, &arch));
  CHECK_OK(tunnelscan_cutter_new(a, arch, &list, 0.5, 50, TUNNELSCAN_PLANE_NORMAL, &cutter));
  if (check_failures) return 1;

  section = malloc(sizeof *section * n);
  routed = malloc(sizeof *routed * n);
  CHECK_OK(tunnelscan_cutter_route_d(cutter, xyz, n, 0, section, routed));
  CHECK_OK(tunnelscan_cutter_scan_file(cutter, in_dir(argv[1], "tunnel.las"), las, SECTIONS, &decoded_las));
  CHECK_OK(tunnelscan_cutter_scan_file(cutter, in_dir(argv[1], "tunnel.copc.laz"), copc, SECTIONS, &decoded_copc));
  if (check_failures) return 1;
  CHECK(decoded_las == n);
  CHECK(decoded_copc > 0 && decoded_copc < n);

  for (k = 0; k < SECTIONS; k++) {
    const size_t *idx = NULL;
    const tunnelscan_section_point *pts = NULL;
    size_t m = 0, j = 0, mc = 0;
    tunnelscan_section_point *sl, *sc;
    CHECK_OK(tunnelscan_slab_get(las[k], &idx, &pts, &m));
    /* LAS: the routed points of section k, in file order. */
    for (i = 0; i < n; i++) {
      if (section[i] != (int64_t)k) continue;
      CHECK(j < m);
      if (j >= m) break;
      CHECK(idx[j] == i);
      CHECK(pts[j].u == routed[i].u && pts[j].v == routed[i].v && pts[j].w == routed[i].w);
      CHECK(pts[j].deviation == routed[i].deviation);
      j++;
    }
    CHECK(j == m && m > 20);
    routed_total += m;
    /* COPC: the same points. */
    sl = sorted_points(las[k], &m);
    sc = sorted_points(copc[k], &mc);
    CHECK(mc == m);
    for (j = 0; j < m && j < mc; j++) {
      CHECK(by_uvw(&sl[j], &sc[j]) == 0 && sl[j].deviation == sc[j].deviation);
    }
    CHECK_OK(tunnelscan_slab_get(copc[k], &idx, &pts, &mc));
    for (j = 0; j < mc; j++) CHECK(idx[j] < n && (j == 0 || idx[j - 1] < idx[j]));
    printf("section %zu at %.1f: %zu points (LAS and COPC)\n", k, at[k], m);
    free(sl), free(sc);
    tunnelscan_slab_free(las[k]);
    tunnelscan_slab_free(copc[k]);
  }
  printf("%zu points in the file; COPC decoded %llu\n", n, (unsigned long long)decoded_copc);
  CHECK(routed_total > 0);
  /* A file that is no point cloud in any format (a text header and no data
   * line: a CSV of x, y, z would be a text cloud): refused naming it, no slab
   * made. */
  for (k = 0; k < SECTIONS; k++) las[k] = NULL;
  {
    char bad[] = "/tmp/tunnelscan-not-a-cloud-XXXXXX";
    int fd = mkstemp(bad);
    CHECK(fd >= 0 && write(fd, "not a point cloud\n", 18) == 18);
    if (fd >= 0) close(fd);
    CHECK(tunnelscan_cutter_scan_file(cutter, bad, las, SECTIONS, NULL) == TUNNELSCAN_STATUS_PARSE_ERROR);
    CHECK(last_error_has("tunnelscan-not-a-cloud") && las[0] == NULL);
    unlink(bad);
  }
  free(xyz), free(section), free(routed);
  tunnelscan_cutter_free(cutter);
  tunnelscan_profile_free(arch);
  tunnelscan_alignment_free(a);
  if (check_failures) {
    fprintf(stderr, "%d check(s) failed\n", check_failures);
    return 1;
  }
  printf("test_scan_file: all checks passed\n");
  return 0;
}
