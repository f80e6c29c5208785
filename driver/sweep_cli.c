/* sweep_cli.c -- fibflow-sweep's command line: options, usage and --help. */
#include <stdio.h>
#include <string.h>

#include "sweep_prog.h"



static const char usage_line[] =
    "usage: mpirun -np P fibflow-sweep SWEEP.ini -o OUT.h5 [--resume] [--force] [--dry-run] [--quiet]\n"
    "       fibflow-sweep --help | --version\n";

int fs_parse_args(int argc, char **argv, options *o, int loud) {
  int only_files = 0;
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (!only_files && a[0] == '-' && a[1]) {
      if (strcmp(a, "--") == 0) only_files = 1;
      else if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) o->help = 1;
      else if (strcmp(a, "-V") == 0 || strcmp(a, "--version") == 0) o->version = 1;
      else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) o->quiet = 1;
      else if (strcmp(a, "--resume") == 0) o->resume = 1;
      else if (strcmp(a, "--force") == 0) o->force = 1;
      else if (strcmp(a, "-n") == 0 || strcmp(a, "--dry-run") == 0) o->dry_run = 1;
      else if (strcmp(a, "-o") == 0 || strcmp(a, "--output") == 0 ||
               strncmp(a, "--output=", 9) == 0) {
        const char *val = a[1] == '-' && a[8] == '=' ? a + 9 : (i + 1 < argc ? argv[++i] : NULL);
        if (!val || !*val) {
          if (loud) driver_say(0, PROG ": %s needs a file name", a);
          return EXIT_BAD_INPUT;
        }
        o->out = val;
      } else {
        if (loud) driver_say(0, PROG ": unknown option \"%s\" (see " PROG " --help)", a);
        return EXIT_BAD_INPUT;
      }
    } else if (o->sweep_file) {
      if (loud) driver_say(0, PROG ": %s: a second sweep file (one only; the first is %s)", a, o->sweep_file);
      return EXIT_BAD_INPUT;
    } else {
      o->sweep_file = a;
    }
  }
  if (!o->help && !o->version && !o->sweep_file) {
    if (loud) fputs(usage_line, stderr);
    return EXIT_BAD_INPUT;
  }
  return 0;
}


void fs_print_help(void) {
  fputs(usage_line, stdout);
  fputs(
      "\n"
      "Runs every scene of a sweep file and gathers them into one HDF5 file.\n"
      "SWEEP.ini is a fibflow scene file (the base scene; see fibflow --help) plus\n"
      "\n"
      "  [sweep]                 each key a scene key, each value a comma-separated list;\n"
      "  fiber.z0 = 5, 10, 15    the runs are the Cartesian product of the lists\n"
      "  fiber.A = 0.25, 0.5, 1\n"
      "  fiber.k = 2.5, 5, 10\n"
      "  fiber.N = 10:40:10      a range start:stop:step (10, 20, 30, 40; stop kept when\n"
      "                          hit within 1e-9 |step|), mixed with items as 1, 5:9:2, 20\n"
      "  [sweep.zip]             keys of [sweep] whose lists vary together\n"
      "  keys = fiber.A, fiber.k (equal lengths)\n"
      "\n"
      "Runs are numbered as nested loops in file order (first key slowest).  Every\n"
      "run is validated before any starts.  Each run's id is a hash of its resolved\n"
      "parameters (16 hex digits), the same on every machine and rank count.\n"
      "\n"
      "  -o, --output FILE  the sweep file to write (default: output.file if the sweep\n"
      "                     file gives it); it must not exist unless --resume\n"
      "      --resume       continue OUT.h5 made from the same sweep text: keep the\n"
      "                     complete runs, delete incomplete ones, run the rest\n"
      "      --force        replace an existing OUT.h5 (a fibflow file of another sweep,\n"
      "                     or not a fibflow output at all) instead of refusing\n"
      "  -n, --dry-run      list the runs (with --resume: which are done) and exit\n"
      "  -q, --quiet        no progress lines, no closing summary\n"
      "  -h, --help         this text\n"
      "  -V, --version      version and git revision\n"
      "\n"
      "Output: /runs/<id>/ holds each run's fibflow tree (h5md, particles,\n"
      "observables, fibflow, parameters with equivalent.* = the vm = 1 values) and the\n"
      "attribute complete = 1, written last; /summary/<column> one row per run in run\n"
      "order: id, the swept keys, status, n_flips, tau1, tau2, dz_per_tau,\n"
      "migration_rate, lag_rate, n_rhs, cpu_s (fiber 1; NaN when missing); /sweep the\n"
      "sweep text, its hash and complete = 1 when every run is complete.\n"
      "\n"
      "Rank 0 schedules (longest runs first) and writes; ranks 1..P-1 compute (with\n"
      "P = 1 rank 0 computes too), one BLAS thread each.  On a machine with C cores\n"
      "use P = C + 1 (mpirun --oversubscribe): rank 0 mostly sleeps.\n"
      "\n"
      "Exit status: 0 every run ended with a recorded status (failed runs such as\n"
      "wall-contact or max-steps included: the closing line counts them); 2 bad input\n"
      "(one line on stderr, from rank 0); 1 internal failure; 128 + N after signal N\n"
      "(SIGINT, SIGTERM: running runs are recorded as interrupted, not complete;\n"
      "continue with --resume).\n",
      stdout);
}

