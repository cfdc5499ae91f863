/* Minimal test helpers shared by the C tests: CHECK stops the test with the
 * failing expression, its line and the library's last error message. */
#ifndef TUNNELSCAN_TEST_CHECK_H
#define TUNNELSCAN_TEST_CHECK_H

#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>
#include "tunnelscan.h"

static int check_failures = 0;

static void check_fail(const char *expr, const char *file, int line) {
  char msg[512];
  tunnelscan_last_error(msg, sizeof msg, NULL);
  fprintf(stderr, "%s:%d: CHECK(%s) failed; last error: %s\n", file, line, expr, msg);
  check_failures++;
}

#define CHECK(expr) do { if (!(expr)) check_fail(#expr, __FILE__, __LINE__); } while (0)
#define CHECK_OK(call) CHECK((call) == TUNNELSCAN_STATUS_OK)
#define CHECK_NEAR(a, b, tol) CHECK(fabs((double)(a) - (double)(b)) <= (tol))

/* The last error message contains `needle`. */
static int last_error_has(const char *needle) {
  char msg[1024];
  tunnelscan_last_error(msg, sizeof msg, NULL);
  return strstr(msg, needle) != NULL;
}

#endif
