/* fib_h5.h -- HDF5 output in the H5MD 1.1 layout of physics.md section 7.
 *
 * A writer fills one run's tree (h5md header, /particles/fiber, /observables,
 * /fibflow, /parameters) under a root group: the file root of a single-run file,
 * or /runs/<id> of a sweep file.  Time series are chunked, shuffled and
 * deflated, appended one frame at a time; object time stamps are off so two
 * identical runs give identical files apart from timings and provenance.
 *
 * Single-run files are written under a temporary name (path + ".part"),
 * flushed periodically (every FIB_H5_FLUSH_FRAMES frames or FIB_H5_FLUSH_S
 * seconds) and renamed to path by fib_h5_close, also after an interrupted run.
 */
#ifndef FIB_H5_H
#define FIB_H5_H

#include <stddef.h>
#include <hdf5.h>
#include "fib_scene.h"
#include "fib_run.h"

#define FIB_H5_FLUSH_FRAMES 200
#define FIB_H5_FLUSH_S 30.0

/* What the caller knows of provenance; the library adds versions, compiler,
 * host and UTC date.  Strings are borrowed; NULL is written as "". */
typedef struct fib_provenance {
  const char *command_line; /* the program's argv joined by spaces */
  const char *scene_text;   /* the input as given: scene file text plus --set lines */
} fib_provenance;

typedef struct fib_h5 fib_h5;

/* Create path + ".part" (truncating a stale one), write the static parts
 * (h5md header, box, fiber_index, /parameters with provenance) for the
 * validated scene s.  NULL on failure with *status (FIB_EIO) and msg naming
 * the path and the reason. */
fib_h5 *fib_h5_create(const char *path, const fib_scene *s, const fib_provenance *p,
                      int *status, char *msg, size_t len);

/* Same, into an existing group loc (e.g. /runs/<id> of a sweep file, created by
 * the caller); no temporary name, no rename. */
fib_h5 *fib_h5_create_in(hid_t loc, const fib_scene *s, const fib_provenance *p,
                         int *status, char *msg, size_t len);

/* Append one frame (a fib_run_hooks.frame-compatible call: ctx is the fib_h5*).
 * Returns 0 or FIB_EIO. */
int fib_h5_frame(void *ctx, const fib_frame *fr);

/* Write /fibflow (run summary attributes, per-fiber flips and tau, soft links),
 * flush.  Returns 0 or FIB_EIO. */
int fib_h5_finish(fib_h5 *w, const fib_run_summary *sum, char *msg, size_t len);

/* Close; for files from fib_h5_create also rename path.part -> path.
 * Returns 0 or FIB_EIO (msg says why).  w is freed in every case; NULL does nothing. */
int fib_h5_close(fib_h5 *w, char *msg, size_t len);

/* Attribute helpers for callers that add to a fibflow tree (fibflow-sweep): a
 * scalar attribute `name` on obj, replacing one of the same name, in the file
 * types the writer uses (little-endian f64, int64, int32; strings fixed-length,
 * NUL-terminated, ASCII or UTF-8 when utf8 != 0; s = NULL writes "").
 * Return 0, or < 0 on an HDF5 failure. */
int fib_h5_attr_f64(hid_t obj, const char *name, double x);
int fib_h5_attr_i64(hid_t obj, const char *name, long long i);
int fib_h5_attr_i32(hid_t obj, const char *name, int i);
int fib_h5_attr_str(hid_t obj, const char *name, const char *s, int utf8);

/* A fixed-length string type of n bytes (NUL-terminated, ASCII or UTF-8) for
 * reading and writing such strings; the caller closes it (H5Tclose).  < 0 on failure. */
hid_t fib_h5_string_type(size_t n, int utf8);

#endif
