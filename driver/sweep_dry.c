/* sweep_dry.c -- --dry-run: the listing of the runs (and, with --resume,
 * which are done). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sweep_prog.h"


void fs_print_runs(const sweep *sw, const size_t *order, const char *done) {
  size_t n = sweep_runs(sw), nk = sweep_keys(sw);
  size_t *pos = malloc(n * sizeof *pos), *width = calloc(nk ? nk : 1, sizeof *width);
  if (pos)
    for (size_t q = 0; q < n; q++) pos[order[q]] = q + 1;
  int zipped = 0;
  for (size_t k = 0; k < nk && width; k++) {
    zipped |= sweep_key_zipped(sw, k);
    width[k] = strlen(sweep_key(sw, k)) + (size_t)sweep_key_zipped(sw, k);
    for (size_t r = 0; r < n; r++)
      if (strlen(sweep_item(sw, r, k)) > width[k]) width[k] = strlen(sweep_item(sw, r, k));
  }
  printf("# %zu run%s; order: dispatch order (longest expected first)%s%s\n", n, n == 1 ? "" : "s",
         done ? "; state: done (complete in the file) or run" : "",
         zipped ? "; *: zipped keys (vary together)" : "");
  printf("%5s  %-16s  %5s", "run", "id", "order");
  if (done) printf("  %-5s", "state");
  for (size_t k = 0; k < nk; k++) {
    char name[80];
    snprintf(name, sizeof name, "%s%s", sweep_key(sw, k), sweep_key_zipped(sw, k) ? "*" : "");
    printf("  %-*s", width && k + 1 < nk ? (int)width[k] : 0, name);
  }
  printf("\n");
  for (size_t r = 0; r < n; r++) {
    printf("%5zu  %-16s  %5zu", r + 1, sweep_id(sw, r), pos ? pos[r] : 0);
    if (done) printf("  %-5s", done[r] ? "done" : "run");
    for (size_t k = 0; k < nk; k++)
      printf("  %-*s", width && k + 1 < nk ? (int)width[k] : 0, sweep_item(sw, r, k));
    printf("\n");
  }
  free(pos);
  free(width);
}


static int by_str(const void *a, const void *b) { return strcmp(a, b); }

int fs_stream_runs(sweep *sw, const fib_ini *ini, const char *file, const char *resume_path,
                   const char *text, char *msg, size_t len) {
  size_t n = sweep_runs(sw), nk = sweep_keys(sw), nid = 0;
  char (*ids)[SWEEP_ID_LEN] = NULL;
  if (resume_path && access(resume_path, F_OK) == 0) {
    int code = fs_complete_ids(resume_path, text, &ids, &nid, msg, len);
    if (code) return code;
  }
  int zipped = 0;
  for (size_t k = 0; k < nk; k++) zipped |= sweep_key_zipped(sw, k);
  printf("# %zu runs, listed one at a time as each is validated (more than %d: no dispatch "
         "order; a repeated scene is found when the sweep runs)%s%s\n",
         n, SWEEP_LIST_MAX, ids ? "; state: done (complete in the file) or run" : "",
         zipped ? "; *: zipped keys (vary together)" : "");
  printf("%7s  %-16s", "run", "id");
  if (ids) printf("  %-5s", "state");
  for (size_t k = 0; k < nk; k++)
    printf("  %s%s", sweep_key(sw, k), sweep_key_zipped(sw, k) ? "*" : "");
  printf("\n");
  int code = 0;
  for (size_t r = 0; r < n && !code; r++) {
    fib_scene *s = NULL;
    char id[SWEEP_ID_LEN];
    int st = sweep_build(sw, ini, file, r, &s, id, msg, len);
    if (st) {
      code = driver_exit_code(st);
      break;
    }
    fib_scene_free(s);
    printf("%7zu  %-16s", r + 1, id);
    if (ids) printf("  %-5s", bsearch(id, ids, nid, sizeof *ids, by_str) ? "done" : "run");
    for (size_t k = 0; k < nk; k++)
      printf("  %-*s", (int)(strlen(sweep_key(sw, k)) + (size_t)sweep_key_zipped(sw, k)),
             sweep_item(sw, r, k));
    printf("\n");
    if (ferror(stdout)) code = EXIT_INTERNAL;
  }
  free(ids);
  if (fflush(stdout) && !code) code = EXIT_INTERNAL;
  return code;
}
