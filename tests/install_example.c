/* Bead velocities U = M F + U_amb of a scene's initial configuration, with a
 * unit force along x on bead 1.  Build against an installed fibflow:
 *   cc -std=c99 example.c $(pkg-config --cflags --libs fibflow)  */
#include <stdio.h>
#include <stdlib.h>
#include <fibflow.h>

int main(int argc, char **argv) {
  char msg[512];
  int st;
  fib_scene *s = argc > 1 ? fib_scene_read_ini(argv[1], &st, msg, sizeof msg)
                          : fib_scene_read_ini_text("built-in", "[fiber]\nN = 3\n", &st, msg, sizeof msg);
  fib_mobility *m = s ? fib_scene_mobility(s, &st, msg, sizeof msg) : NULL;
  if (!m) return fprintf(stderr, "%s\n", msg), 2;
  size_t n = fib_scene_beads(s);
  double *r = malloc(3 * n * sizeof *r), *F = calloc(3 * n, sizeof *F), *U = malloc(3 * n * sizeof *U);
  if (!r || !F || !U) return fprintf(stderr, "out of memory\n"), 1;
  fib_scene_initial_positions(s, r);
  F[0] = 1.0;
  if ((st = fib_mobility_velocity(m, r, F, U))) return fprintf(stderr, "%s\n", fib_strerror(st)), 1;
  for (size_t i = 0; i < n; i++) printf("%zu %.17g %.17g %.17g\n", i + 1, U[3 * i], U[3 * i + 1], U[3 * i + 2]);
  printf("fibflow %s, rung %s\n", fib_version(), m->type->name);
  free(r), free(F), free(U);
  fib_mobility_free(m);
  fib_scene_free(s);
  return 0;
}
