/* scene_ini.h -- scene files and --set overrides, shared by fibflow and fibflow-sweep.
 *
 * Not library API: the library knows nothing of INI files (style.md).  This
 * module reads an INI file with libinih into a fib_scene through the library's
 * one validating setter, fib_scene_set, applies `--set section.key=value`
 * overrides through the same setter, remembers for every key where it was
 * given (file and line, or the option), and turns every error into one line:
 *
 *   FILE:LINE: KEY = VALUE: reason        a key of the scene file
 *   FILE:LINE: reason                     a line that is not key = value
 *   FILE: reason                          the file itself (missing, unreadable)
 *   --set KEY=VALUE: reason               a --set override
 *   -o VALUE: reason                      an option mapped to a key (scene_ini_set_option)
 *
 * Cross-key errors found by fib_scene_validate are reported at the line (or
 * option) where the offending key was given.  INI details: sections [fiber],
 * [fiber.2], ..., [channel], [flow], [model], [run], [output]; comments start a
 * line with ';' or '#', or follow whitespace with ';'; lines are at most 197
 * characters; indentation is ignored (no continuation lines); a key may appear
 * once per file.  Programs that accept more sections (fibflow-sweep's [sweep],
 * [sweep.zip]) register them with scene_ini_allow_section.
 *
 * All messages are written into caller buffers; nothing here prints or exits.
 */
#ifndef SCENE_INI_H
#define SCENE_INI_H

#include <stddef.h>
#include "fib_scene.h"

typedef struct scene_ini scene_ini;

/* Handler of an extra section: one call per key, in file (or command-line)
 * order.  Returns FIB_SUCCESS, or a status with the bare reason in
 * why[0..len) (the caller adds "FILE:LINE: KEY = VALUE: ").  source is the
 * file name or "--set"; line is 0 for --set. */
typedef int scene_ini_section_fn(void *ctx, const char *section, const char *name,
                                 const char *value, const char *source, int line,
                                 char *why, size_t len);

/* A reader holding a default scene.  NULL when out of memory. */
scene_ini *scene_ini_alloc(void);

/* Free the reader and its scene; NULL does nothing. */
void scene_ini_free(scene_ini *ini);

/* Accept section `section` (exact name, e.g. "sweep") and pass its keys to fn.
 * At most 8 extra sections.  FIB_SUCCESS, FIB_EINVAL or FIB_ENOMEM. */
int scene_ini_allow_section(scene_ini *ini, const char *section, scene_ini_section_fn *fn,
                            void *ctx);

/* Read the scene file `path` and set every key it gives.  Stops at the first
 * error (the scene then holds the keys before it).  Statuses: FIB_SUCCESS,
 * FIB_EIO (cannot read), FIB_EVALUE (syntax, long line, malformed value),
 * FIB_EKEY (unknown section or key, key given twice, key outside a section),
 * FIB_ERANGE, FIB_ENAME, FIB_ENOMEM; msg is the one-line error. */
int scene_ini_read_file(scene_ini *ini, const char *path, char *msg, size_t len);

/* *text = the whole file at path, NUL-terminated, *n_out its length (may be NULL):
 * at most 1 MiB, no NUL byte; `what` names the kind of file in the size message
 * ("scene file", "sweep file").  The caller frees *text.  FIB_SUCCESS, FIB_EIO
 * (unreadable, too large), FIB_EVALUE (a NUL byte, with its line), FIB_ENOMEM,
 * FIB_EINVAL; msg is the one-line error naming the path. */
int scene_ini_load_text(const char *path, const char *what, char **text, size_t *n_out, char *msg,
                        size_t len);

/* Same for INI text held in memory; `name` stands for the file in messages
 * and origins (e.g. the embedded default scene). */
int scene_ini_read_text(scene_ini *ini, const char *name, const char *text, char *msg,
                        size_t len);

/* Apply one --set argument "section.key=value" (split at the first '=';
 * blanks around key and value are dropped; the section is what precedes the
 * last dot of the key).  A later override of the same key wins.  Statuses as
 * for scene_ini_read_file (FIB_EVALUE when there is no '='). */
int scene_ini_set_arg(scene_ini *ini, const char *arg, char *msg, size_t len);

/* Apply an option that stands for a scene key (e.g. option "-o" for
 * output.file).  Errors read "OPTION VALUE: reason". */
int scene_ini_set_option(scene_ini *ini, const char *option, const char *key,
                         const char *value, char *msg, size_t len);

/* fib_scene_validate, with the error placed where the offending key was
 * given.  Statuses of fib_scene_validate. */
int scene_ini_validate(scene_ini *ini, char *msg, size_t len);

/* Format `reason` about scene key `key` where it was given, in the forms
 * above, or as "KEY = VALUE: reason" with the scene's value when the key was
 * not given (e.g. an output path the writer cannot create).  Returns status. */
int scene_ini_report(const scene_ini *ini, const char *key, int status, const char *reason,
                     char *msg, size_t len);

/* The scene (owned by the reader). */
fib_scene *scene_ini_scene(const scene_ini *ini);

/* The input as given: every text read (each ending in a newline), then one
 * line per override ("--set ARG", "-o VALUE"), in order.  Owned by the reader. */
const char *scene_ini_text(const scene_ini *ini);

/* The validated scene s as a runnable INI text: a comment line `header`
 * (none if NULL), then every key of fib_scene_value_at with its effective
 * value (reals %.17g, model.rung as resolved), section by section, so that
 * reading it back gives the same scene (the /parameters/scene_text of a run,
 * README "Continuing and replaying runs").  Newly allocated; NULL when out of
 * memory or when a word holds a character INI cannot carry (a newline, a
 * leading or trailing blank, " ;").  output_file, when not NULL, stands for
 * the scene's output.file (a sweep run's scene holds its group there). */
char *scene_ini_resolved_text(const fib_scene *s, const char *header, const char *output_file);

/* Where key (a --set name such as "fiber.2.z0") was last given: 1 with
 * *source (file name, "--set" or the option), *line (0 for options) and
 * *value (the text given), else 0.  Pointers owned by the reader. */
int scene_ini_origin(const scene_ini *ini, const char *key, const char **source, int *line,
                     const char **value);

/* The program's argv joined by spaces and shell-quoted where needed, so the
 * command can be re-run from the provenance it is written to.  Newly allocated
 * (free it); NULL when out of memory. */
char *scene_ini_command_line(int argc, char **argv);

/* Exit statuses shared by both programs: 2 bad input, 1 internal failure. */
#define EXIT_BAD_INPUT 2
#define EXIT_INTERNAL 1

/* Print one line (fmt, printf-style, plus a newline) on stderr; returns code, so
 * that `return driver_say(EXIT_BAD_INPUT, "...")` reads as what it does. */
int driver_say(int code, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The exit status of a library status: out of memory and internal errors are
 * internal failures (1), everything else is bad input (2). */
int driver_exit_code(int status);

#endif
