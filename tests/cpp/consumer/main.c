/* A C program built against the installed library through pkg-config. */
#include <tunnelscan.h>

#include <stdio.h>
#include <string.h>

int main(void) {
  printf("tunnelscan %s\n", tunnelscan_version());
  return strcmp(tunnelscan_version(), TUNNELSCAN_VERSION_STRING) == 0 ? 0 : 1;
}
