/* sweep_agree.c -- the ranks agree: one outcome for every rank (rank 0's
 * message printed once), and the sweep text read by rank 0 for broadcasting. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <mpi.h>

#include "sweep_prog.h"


/* Every rank passes its own outcome; all return the same code.  Rank 0's error
 * is the one printed; a rank that alone failed prints its own. */
int fs_agree(int code, const char *msg) {
  int c0 = code, cmax = code;
  MPI_Bcast(&c0, 1, MPI_INT, 0, MPI_COMM_WORLD);
  MPI_Allreduce(&code, &cmax, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  if (c0) {
    if (fs_rank == 0 && msg && *msg) driver_say(0, "%s", msg);
    return c0;
  }
  if (cmax && code && msg && *msg) driver_say(0, PROG ": rank %d: %s", fs_rank, msg);
  return cmax;
}

/* Rank 0 reads the sweep file (fib_ini_load_text: the same checks as a scene file) and
 * broadcasts it, so every rank parses the same bytes. */
int fs_read_sweep_text(const char *path, char **text, char *msg, size_t len) {
  return fib_ini_load_text(path, "sweep file", text, NULL, msg, len);
}

