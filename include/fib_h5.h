/* fib_h5.h -- HDF5 output in the H5MD 1.1 layout of doc/model.md section 7.
 *
 * A writer fills one run's tree (h5md header, /particles/fiber, /observables,
 * /fibflow, /parameters) under a root group: the file root of a single-run file,
 * or /runs/<id> of a sweep file.  Time series are chunked, shuffled and
 * deflated, appended one frame at a time; object time stamps are off so two
 * identical runs give identical files apart from timings and provenance.
 *
 * Single-run files follow the output discipline of fib_output.h: the path is
 * claimed (lock, refusals), written under path + ".part", flushed
 * periodically (every FIB_H5_FLUSH_FRAMES frames or FIB_H5_FLUSH_S seconds)
 * and renamed to path by fib_h5_close only when every write, the flush and
 * the close succeeded (also after an interrupted run).  After a failed write
 * nothing more reaches the file (the guard driver, fib_h5_fapl), so the .part
 * keeps what was flushed before and the previous file at path is untouched.
 */
#ifndef FIB_H5_H
#define FIB_H5_H

#ifdef __cplusplus
extern "C" {
#endif

/* Name of the attribute that carries fibflow's units ("d", "d/v_m", ...) on every
 * dataset it writes.  Not H5MD's own `unit`: MDAnalysis's H5MD reader rejects unit
 * strings it does not know (it knows none of fibflow's reduced units) even with
 * convert_units=False, so the file stays readable by every tested reader (doc/output.md "Units and other readers"). */
#define FIB_H5_UNIT_ATTR "fibflow_unit"

#include <stddef.h>
#include <hdf5.h>
#include "fib_scene.h"
#include "fib_run.h"
#include "fib_output.h"

#define FIB_H5_FLUSH_FRAMES 200
#define FIB_H5_FLUSH_S 30.0

/* What the caller knows of provenance; the library adds versions, compiler,
 * host and UTC date.  Strings are borrowed; NULL is written as "". */
typedef struct fib_provenance {
  const char *command_line; /* the program's argv joined by spaces */
  const char *scene_text;   /* the resolved scene as a runnable INI (every key, effective values) */
  const char *scene_input;  /* the input as given: scene file text plus --set lines */
} fib_provenance;

typedef struct fib_h5 fib_h5;

/* Claim path (fib_output_claim with flags: FIB_OUTPUT_FORCE or 0), create
 * path + ".part" and write the static parts (h5md header, box, fiber_index,
 * /parameters with provenance) for the validated scene s.  NULL on failure
 * with *status (FIB_EIO: refused or a failed write; FIB_EINVAL, FIB_ENOMEM)
 * and msg, one line naming the file and the reason (errno text for system
 * errors); nothing is left behind then.  The claim (and its lock) is held
 * until fib_h5_close. */
fib_h5 *fib_h5_create(const char *path, unsigned flags, const fib_scene *s,
                      const fib_provenance *p, int *status, char *msg, size_t len);

/* Same, into an existing group loc (e.g. /runs/<id> of a sweep file, created by
 * the caller); no temporary name, no rename. */
fib_h5 *fib_h5_create_in(hid_t loc, const fib_scene *s, const fib_provenance *p,
                         int *status, char *msg, size_t len);

/* Append one frame (a fib_run_hooks.frame-compatible call: ctx is the fib_h5*).
 * Returns 0 or FIB_EIO. */
int fib_h5_frame(void *ctx, const fib_frame *fr);

/* Write /fibflow (run summary attributes, per-fiber flips and tau, soft links),
 * flush.  When sum->state is set, also /fibflow/continuation, what
 * fib_run_resume needs to go on: attributes t, h (next trial step),
 * frame_velocity (x_lab = x_state + frame_velocity t), frame_origin_t (0),
 * n_steps, n_rhs, n_jac, cpu_s, wall_s (whole run); datasets state [dim]
 * (fib_run.h's y), x_M0 [n_fibers], event_side [n_fibers] (int32) and
 * lag_fit [6 n_fibers] (fib_run_state).  Returns 0 or FIB_EIO. */
int fib_h5_finish(fib_h5 *w, const fib_run_summary *sum, char *msg, size_t len);

/* Flush and close every HDF5 object and the file; for files from
 * fib_h5_create, rename path.part -> path if nothing failed, else leave both
 * as they are (msg says so).  Returns 0 or FIB_EIO (msg: one line naming the
 * file and the errno text).  w is freed and the claim released in every case;
 * NULL does nothing. */
int fib_h5_close(fib_h5 *w, char *msg, size_t len);

/* Give up a file from fib_h5_create before it is finished (e.g. copying a
 * continued run's frames failed): close it, remove path.part, release the
 * claim; path is untouched.  For fib_h5_create_in it only closes.  w is
 * freed; NULL does nothing. */
void fib_h5_discard(fib_h5 *w);

/* Attribute helpers for callers that add to a fibflow tree (fibflow-sweep): a
 * scalar attribute `name` on obj, replacing one of the same name, in the file
 * types the writer uses (little-endian f64, int64, int32; strings fixed-length,
 * NUL-terminated, ASCII or UTF-8 when utf8 != 0; s = NULL writes "").
 * Return 0, or < 0 on an HDF5 failure. */
int fib_h5_attr_f64(hid_t obj, const char *name, double x);
int fib_h5_attr_i64(hid_t obj, const char *name, long long i);
int fib_h5_attr_i32(hid_t obj, const char *name, int i);
int fib_h5_attr_str(hid_t obj, const char *name, const char *s, int utf8);

/* A new file access property list for fibflow's files (the caller closes
 * it): the guard driver (the sec2 driver that, after the first failed write
 * or truncate of a file, lets nothing more reach that file and reports
 * success, so that closing cannot fail and crash HDF5 1.10 at exit; see
 * h5.c) and the strong close degree.  < 0 on failure. */
hid_t fib_h5_fapl(void);

/* The errno of the first failed write to the open file (opened with
 * fib_h5_fapl), 0 if none. */
int fib_h5_file_errno(hid_t file);

/* The most specific reason on HDF5's error stack (the errno text when a
 * system call failed) into buf, "" if none; clears the stack. */
void fib_h5_error_text(char *buf, size_t len);

/* Read every dataset in the group loc (recursively), so that HDF5 checks
 * every chunk's Fletcher32 checksum (written on every time series and array
 * of a run).  Returns 0, or FIB_EIO (FIB_ENOMEM) with msg naming the first
 * dataset that cannot be read and why ("filter returned failure during read"
 * for a damaged chunk).  Allocates one dataset's size at a time. */
int fib_h5_verify(hid_t loc, char *msg, size_t len);

/* ---- reading a run back (continuing, replaying; lib/h5_read.c) ---------- */

/* The text attribute or scalar string dataset `name` of group loc (how
 * scene_text is stored) into *text (malloc'd, NUL-terminated).  FIB_SUCCESS,
 * FIB_EIO (absent or unreadable: msg names it), FIB_ENOMEM. */
int fib_h5_read_text(hid_t loc, const char *name, char **text, char *msg, size_t len);

/* The state stored by fib_h5_finish under root (a run file's "/" or a sweep's
 * /runs/<id>): /fibflow/continuation and the flips of /fibflow/fibers/K.
 * Allocated (fib_run_state_free); NULL with *status FIB_EIO (absent: a file
 * of an older fibflow or of a sweep, or unreadable; msg says which) or
 * FIB_ENOMEM. */
fib_run_state *fib_h5_read_state(hid_t root, int *status, char *msg, size_t len);

/* Hand every frame of the run under root (step, time, positions,
 * observables), in order, to frame(ctx, fr) (fib_run_hooks.frame-compatible,
 * e.g. fib_h5_frame to copy them); stops at the first non-zero return.  Reads
 * one frame at a time.  Returns 0, FIB_EIO (unreadable, inconsistent
 * lengths, or the hook failed: msg says which), FIB_ENOMEM. */
int fib_h5_read_frames(hid_t root, int (*frame)(void *ctx, const fib_frame *fr), void *ctx,
                       char *msg, size_t len);

/* A fixed-length string type of n bytes (NUL-terminated, ASCII or UTF-8) for
 * reading and writing such strings; the caller closes it (H5Tclose).  < 0 on failure. */
hid_t fib_h5_string_type(size_t n, int utf8);

#ifdef __cplusplus
}
#endif

#endif
