/* fib_ini.h -- scene files (INI) and `section.key=value` overrides.
 *
 * The reader both programs, C programs and the Python binding share
 * (README "Scene files").  It reads an INI file with libinih into a fib_scene
 * through the library's one validating setter, fib_scene_set, applies
 * `--set section.key=value` overrides through the same setter, remembers for
 * every key where it was given (file and line, or the option), and turns every
 * error into one line:
 *
 *   FILE:LINE: KEY = VALUE: reason        a key of the scene file
 *   FILE:LINE: reason                     a line that is not key = value
 *   FILE: reason                          the file itself (missing, unreadable)
 *   --set KEY=VALUE: reason               a --set override
 *   -o VALUE: reason                      an option mapped to a key (fib_ini_set_option)
 *
 * Cross-key errors found by fib_scene_validate are reported at the line (or
 * option) where the offending key was given.  INI details: sections [fiber],
 * [fiber.2], ..., [channel], [flow], [model], [run], [output]; comments start a
 * line with ';' or '#', or follow whitespace with ';'; lines are at most 197
 * characters; indentation is ignored (no continuation lines); a key may appear
 * once per file.  Programs that accept more sections (fibflow-sweep's [sweep],
 * [sweep.zip]) register them with fib_ini_allow_section.
 *
 * For one file and nothing else, fib_scene_read_ini is the whole story.
 * All messages are written into caller buffers; nothing here prints or exits.
 */
#ifndef FIB_INI_H
#define FIB_INI_H

#include <stddef.h>
#include "fib_scene.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct fib_ini fib_ini;

/* Handler of an extra section: one call per key, in file (or command-line)
 * order.  Returns FIB_SUCCESS, or a status with the bare reason in
 * why[0..len) (the caller adds "FILE:LINE: KEY = VALUE: ").  source is the
 * file name or "--set"; line is 0 for --set. */
typedef int fib_ini_section_fn(void *ctx, const char *section, const char *name,
                                 const char *value, const char *source, int line,
                                 char *why, size_t len);

/* A reader holding a default scene.  NULL when out of memory. */
fib_ini *fib_ini_alloc(void);

/* Free the reader and its scene; NULL does nothing. */
void fib_ini_free(fib_ini *ini);

/* Accept section `section` (exact name, e.g. "sweep") and pass its keys to fn.
 * At most 8 extra sections.  FIB_SUCCESS, FIB_EINVAL or FIB_ENOMEM. */
int fib_ini_allow_section(fib_ini *ini, const char *section, fib_ini_section_fn *fn,
                            void *ctx);

/* Read the scene file `path` and set every key it gives.  Stops at the first
 * error (the scene then holds the keys before it).  Statuses: FIB_SUCCESS,
 * FIB_EIO (cannot read), FIB_EVALUE (syntax, long line, malformed value),
 * FIB_EKEY (unknown section or key, key given twice, key outside a section),
 * FIB_ERANGE, FIB_ENAME, FIB_ENOMEM; msg is the one-line error. */
int fib_ini_read_file(fib_ini *ini, const char *path, char *msg, size_t len);

/* *text = the whole file at path, NUL-terminated, *n_out its length (may be NULL):
 * at most 1 MiB, no NUL byte; `what` names the kind of file in the size message
 * ("scene file", "sweep file").  The caller frees *text.  FIB_SUCCESS, FIB_EIO
 * (unreadable, too large), FIB_EVALUE (a NUL byte, with its line), FIB_ENOMEM,
 * FIB_EINVAL; msg is the one-line error naming the path. */
int fib_ini_load_text(const char *path, const char *what, char **text, size_t *n_out, char *msg,
                        size_t len);

/* Same for INI text held in memory; `name` stands for the file in messages
 * and origins (e.g. the embedded default scene). */
int fib_ini_read_text(fib_ini *ini, const char *name, const char *text, char *msg,
                        size_t len);

/* Apply one --set argument "section.key=value" (split at the first '=';
 * blanks around key and value are dropped; the section is what precedes the
 * last dot of the key).  A later override of the same key wins.  Statuses as
 * for fib_ini_read_file (FIB_EVALUE when there is no '='). */
int fib_ini_set_arg(fib_ini *ini, const char *arg, char *msg, size_t len);

/* Apply an option that stands for a scene key (e.g. option "-o" for
 * output.file).  Errors read "OPTION VALUE: reason". */
int fib_ini_set_option(fib_ini *ini, const char *option, const char *key,
                         const char *value, char *msg, size_t len);

/* fib_scene_validate, with the error placed where the offending key was
 * given.  Statuses of fib_scene_validate. */
int fib_ini_validate(fib_ini *ini, char *msg, size_t len);

/* Format `reason` about scene key `key` where it was given, in the forms
 * above, or as "KEY = VALUE: reason" with the scene's value when the key was
 * not given (e.g. an output path the writer cannot create).  Returns status. */
int fib_ini_report(const fib_ini *ini, const char *key, int status, const char *reason,
                     char *msg, size_t len);

/* The scene (owned by the reader). */
fib_scene *fib_ini_scene(const fib_ini *ini);

/* The input as given: every text read (each ending in a newline), then one
 * line per override ("--set ARG", "-o VALUE"), in order.  Owned by the reader. */
const char *fib_ini_text(const fib_ini *ini);

/* The validated scene s as a runnable INI text: a comment line `header`
 * (none if NULL), then every key of fib_scene_value_at with its effective
 * value (reals %.17g, model.rung as resolved), section by section, so that
 * reading it back gives the same scene (the /parameters/scene_text of a run,
 * README "Continuing and replaying runs").  Newly allocated; NULL when out of
 * memory or when a word holds a character INI cannot carry (a newline, a
 * leading or trailing blank, " ;").  output_file, when not NULL, stands for
 * the scene's output.file (a sweep run's scene holds its group there). */
char *fib_ini_resolved_text(const fib_scene *s, const char *header, const char *output_file);

/* Where key (a --set name such as "fiber.2.z0") was last given: 1 with
 * *source (file name, "--set" or the option), *line (0 for options) and
 * *value (the text given), else 0.  Pointers owned by the reader. */
int fib_ini_origin(const fib_ini *ini, const char *key, const char **source, int *line,
                     const char **value);

/* The validated scene of the INI file at path (the default scene for every
 * key it does not give), newly allocated: free it with fib_scene_free.  NULL
 * on failure with *status (as for fib_ini_read_file and fib_ini_validate;
 * status may be NULL) and the one-line error in msg. */
fib_scene *fib_scene_read_ini(const char *path, int *status, char *msg, size_t len);

/* Same for INI text in memory; `name` stands for the file in messages. */
fib_scene *fib_scene_read_ini_text(const char *name, const char *text, int *status, char *msg,
                                   size_t len);

#ifdef __cplusplus
}
#endif

#endif
