/* install_example.c -- compiled against an installed libfibflow by
 * tests/cli-install.sh: the umbrella header, pkg-config flags and both
 * libraries must be usable from outside the source tree. */
#include <stdio.h>
#include <string.h>
#include <fibflow.h>

int main(void) {
  fib_scene *s = fib_scene_alloc();
  char msg[256], bad[64];
  if (!s || fib_scene_set(s, "fiber.N", "3", msg, sizeof msg) ||
      fib_scene_validate(s, bad, sizeof bad, msg, sizeof msg))
    return 1;
  fib_mobility *m = fib_mobility_alloc(fib_mobility_lookup("rpy"), 1, 0, 50.0, NULL);
  double r[3] = {0, 0, 10}, F[3] = {3, 0, 0}, U[3];
  int ok = m && fib_mobility_apply(m, r, F, U) == FIB_SUCCESS && U[0] == 1.0;
  printf("fibflow %s: %s\n", fib_version(), ok ? "ok" : "FAILED");
  fib_mobility_free(m);
  fib_scene_free(s);
  return ok ? 0 : 1;
}
