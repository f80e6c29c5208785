/* fib_output.h -- the output discipline shared by fibflow and fibflow-sweep.
 *
 * A result file is the user's data, so before anything is created or
 * truncated an output is claimed:
 *
 *   1. An exclusive, non-blocking flock(2) on a lock file beside the final
 *      path (PATH.lock).  The kernel releases it when the holder dies, so a
 *      kill -9 never blocks a later run.  Held until fib_output_free, which
 *      removes the lock file while still holding the lock; a process that
 *      locked a lock file that was removed meanwhile notices (its inode is no
 *      longer at PATH.lock) and tries again.  Some network filesystems (NFS
 *      without lockd, some FUSE mounts) accept flock without enforcing it
 *      between hosts: there the lock only protects writers on one host.
 *   2. Refusals (status FIB_EIO, one line in msg naming the file):
 *      - another process holds the lock (another fibflow is writing it);
 *      - PATH (or PATH.part) is a symbolic link, a directory, or anything
 *        but a regular file (a device, a FIFO, a socket);
 *      - PATH exists and is not a fibflow output (an HDF5 file with the
 *        /h5md and /fibflow groups of a run, or /sweep and /runs of a sweep),
 *        unless FIB_OUTPUT_FORCE;
 *      - PATH.part exists: a run that was killed left it, and its frames up
 *        to its last flush are readable with h5py; refused unless
 *        FIB_OUTPUT_FORCE (which removes it).
 *   3. The caller writes the temporary name (fib_output_part: PATH.part, or
 *      PATH itself with FIB_OUTPUT_IN_PLACE, the sweep's file written in
 *      place and resumed) and, only after a successful flush and close, calls
 *      fib_output_commit, which fsyncs the file and renames PATH.part to PATH
 *      (atomic on one filesystem).  After a failed write the caller does not
 *      commit: the previous PATH stays untouched and PATH.part keeps what was
 *      flushed.
 *
 * Paths are at most FIB_PATH_MAX - 8 bytes.  The library never prints; every
 * failure is a status and a message.  Not thread-safe (one claim per path
 * per process).
 */
#ifndef FIB_OUTPUT_H
#define FIB_OUTPUT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Flags of fib_output_claim. */
#define FIB_OUTPUT_FORCE 1u    /* replace a non-fibflow PATH; overwrite a stale PATH.part */
#define FIB_OUTPUT_IN_PLACE 2u /* the caller writes PATH itself (no .part, no rename) */

typedef struct fib_output fib_output;

/* Claim the output `path` (steps 1 and 2 above; see flags).  Without
 * FIB_OUTPUT_IN_PLACE it also creates PATH.part, empty, exclusively
 * (O_EXCL | O_NOFOLLOW), so the caller's HDF5 create truncates only a file
 * this claim made.  Returns the claim (allocated; fib_output_free) or NULL
 * with *status = FIB_EIO (refused, or a system call failed: msg names the
 * file and gives the errno text), FIB_EINVAL (NULL or empty path, path too
 * long) or FIB_ENOMEM; nothing is left behind on failure. */
fib_output *fib_output_claim(const char *path, unsigned flags, int *status, char *msg,
                             size_t len);

/* The final path and the name to write (PATH.part, or PATH when in place);
 * owned by the claim. */
const char *fib_output_path(const fib_output *o);
const char *fib_output_part(const fib_output *o);

/* 1 if PATH existed (as a regular file) when it was claimed. */
int fib_output_existed(const fib_output *o);

/* fsync PATH.part and rename it to PATH (for an in-place claim: fsync PATH).
 * Call only after the file was flushed and closed without error.  Returns 0
 * or FIB_EIO with msg naming both files and the errno text. */
int fib_output_commit(fib_output *o, char *msg, size_t len);

/* Remove PATH.part (a claim whose file could not even be started: nothing
 * worth keeping).  Returns 0 or FIB_EIO.  Does nothing for in-place claims. */
int fib_output_discard(fib_output *o, char *msg, size_t len);

/* Release the lock (removing PATH.lock) and free the claim; never touches
 * PATH or PATH.part.  NULL does nothing. */
void fib_output_free(fib_output *o);

/* 1 if `path` is a fibflow output (run or sweep file) by content, 0 if not
 * (not HDF5, or HDF5 without fibflow's groups), -1 if it cannot be read
 * (then msg says why). */
int fib_output_is_fibflow(const char *path, char *msg, size_t len);

/* Write into buf (NUL-terminated, truncated to len) the string s with every
 * byte that is not printable ASCII or part of a valid UTF-8 sequence quoted
 * as \xNN, and every control character too, so a message stays one line
 * whatever a file name or value contains.  Returns buf. */
char *fib_output_quote(const char *s, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif
