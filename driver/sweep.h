/* sweep.h -- sweep files: [sweep] and [sweep.zip] expanded into validated runs.
 *
 * Not library API, and free of MPI (so it is unit-tested in tests/check_sweep.c):
 * fibflow-sweep reads a sweep file with fib_ini (the base scene: the same
 * keys as fibflow) plus two sections registered here (doc/model.md section 10):
 *
 *   [sweep]              each key a scene key, each value a comma-separated list
 *   fiber.z0 = 5, 10, 15
 *   fiber.A  = 0.25, 0.5, 1
 *   fiber.k  = 2.5, 5, 10
 *   [sweep.zip]          keys whose lists vary together (equal lengths)
 *   keys = fiber.A, fiber.k
 *
 * An item start:stop:step of a numeric key is a range, expanded in place as
 * the file is read (doc/sweeps.md "Ranges"): start + i step up to the last
 * value within 1e-9 |step| of stop, integers for integer keys.
 *
 * The runs are the Cartesian product of the lists, the zipped keys counting as
 * one factor placed where the first of them stands in [sweep].  Run (row)
 * numbers follow nested loops in file order: the first factor varies slowest.
 * Every run is the base scene with its values set through fib_scene_set and
 * passes fib_scene_validate and fib_run_alloc before any run starts.
 *
 * A run's id is the 64-bit FNV-1a hash of its resolved parameters (every key of
 * fib_scene_value_at except output.file, "key=value\n", reals as %.17g,
 * model.rung as resolved; fiber.initial as "beads:" and the FNV-1a of the
 * beads read from the file, %.17g one number a line, so the id follows the
 * file's content and not its name, and left out when "none"), printed as 16
 * lowercase hex digits: the same on
 * every rank, every run of the program and whatever the dispatch order.  Two
 * runs that resolve to the same scene are an error (the id names the scene).
 *
 * Errors are one line in the caller's buffer, in fib_ini's forms
 * ("FILE:LINE: KEY = VALUE: reason"); nothing here prints or exits.
 */
#ifndef SWEEP_H
#define SWEEP_H

#include <stddef.h>
#include <stdint.h>
#include "fib_scene.h"
#include "fib_ini.h"
#include "driver_util.h"

#define SWEEP_ID_LEN 17          /* 16 hex digits + NUL */
#define SWEEP_RUNS_MAX 1000000   /* more is almost certainly a typo */
#define SWEEP_LIST_MAX 10000     /* --dry-run lists more runs streaming, one at a time */
#define SWEEP_FNV_OFFSET 0xcbf29ce484222325ULL
#define SWEEP_EQUIV_MAX 64

typedef struct sweep sweep;

/* An empty sweep (no keys: one run).  NULL when out of memory. */
sweep *sweep_alloc(void);

/* Free; NULL does nothing. */
void sweep_free(sweep *sw);

/* Register [sweep] and [sweep.zip] with the reader (before reading the file).
 * Their keys are checked as they are read: [sweep] keys must be scene keys
 * (not output.file) with non-empty comma-separated lists, ranges expanded,
 * whose every item fib_scene_set accepts and none repeated; [sweep.zip] takes `keys` only, a
 * list of at least two distinct names.  FIB_SUCCESS, FIB_EINVAL, FIB_ENOMEM. */
int sweep_attach(sweep *sw, fib_ini *ini);

/* After the file is read: check the zip group (every name a key of [sweep],
 * equal list lengths), expand the product over the base scene of ini, validate
 * every run (errors say where the offending key was given and which run),
 * compute ids and refuse duplicate runs.  `file` names the sweep file in
 * messages.  Statuses: FIB_SUCCESS, FIB_EKEY, FIB_EVALUE, FIB_ERANGE,
 * FIB_EGEOMETRY, FIB_ENAME, FIB_EREFUSED, FIB_ENOMEM. */
int sweep_expand(sweep *sw, const fib_ini *ini, const char *file, char *msg, size_t len);

/* The first part of sweep_expand alone, for listing a sweep too big to hold
 * (--dry-run streams beyond SWEEP_LIST_MAX runs): check the zip group and the
 * lists and count the runs, without building any.  After it sweep_runs,
 * sweep_item and sweep_point_text work, sweep_scene, sweep_id and sweep_cost
 * do not.  Statuses as sweep_expand. */
int sweep_count(sweep *sw, const char *file, char *msg, size_t len);

/* Run r (< sweep_runs) built, validated and refused as by sweep_expand (but
 * not checked against the other runs for duplicates): *scene (allocated;
 * fib_scene_free) and its id.  NULL *scene and a status on failure. */
int sweep_build(sweep *sw, const fib_ini *ini, const char *file, size_t r, fib_scene **scene,
                char id[SWEEP_ID_LEN], char *msg, size_t len);

/* Warnings about values that are valid but ill-advised, one line each through
 * say(ctx, line): run.rtol above DRIVER_RTOL_ADVISED (driver_util.h), once per
 * distinct value -- at the [sweep] line and item when run.rtol is swept
 * ("FILE:LINE: sweep.run.rtol = LIST: value I \"ITEM\": warning: ..."), else
 * where the base scene gave it (driver_rtol_warning).  Works after
 * sweep_count (it reads the lists, not the runs).  Returns the number of
 * warnings. */
size_t sweep_warnings(const sweep *sw, const fib_ini *ini, void (*say)(void *ctx, const char *line),
                      void *ctx);

/* Number of runs (after sweep_expand or sweep_count). */
size_t sweep_runs(const sweep *sw);

/* Swept keys in [sweep] order, and whether key k is zipped. */
size_t sweep_keys(const sweep *sw);
const char *sweep_key(const sweep *sw, size_t k);
int sweep_key_zipped(const sweep *sw, size_t k);

/* The text of key k's value in run `run`: as given in the file, or the value's
 * text expanded from a range (owned by the sweep). */
const char *sweep_item(const sweep *sw, size_t run, size_t k);

/* The validated scene of run `run` (owned by the sweep). */
const fib_scene *sweep_scene(const sweep *sw, size_t run);

/* The run's id: 16 hex digits (owned by the sweep). */
const char *sweep_id(const sweep *sw, size_t run);

/* Expected cost (arbitrary units): t_end x flow speed x beads^2, for
 * scheduling the longest runs first. */
double sweep_cost(const sweep *sw, size_t run);

/* order[sweep_runs] (overwritten): run numbers by decreasing expected cost,
 * ties in run order. */
void sweep_order(const sweep *sw, size_t *order);

/* "fiber.z0 = 5, fiber.N = 10" (the run's swept values as given; "" without
 * keys), truncated to len.  Returns buf. */
char *sweep_point_text(const sweep *sw, size_t run, char *buf, size_t len);

/* FNV-1a (64 bit) of n bytes, continuing from h (start with SWEEP_FNV_OFFSET). */
uint64_t sweep_fnv1a(uint64_t h, const void *data, size_t n);

/* h as 16 lowercase hex digits. */
void sweep_hex(uint64_t h, char out[SWEEP_ID_LEN]);

/* The resolved parameters of a validated scene as text, "key=value\n" per key
 * of fib_scene_value_at but output.file (malloc'd; NULL when out of memory). */
char *sweep_resolved_text(const fib_scene *s);

/* One resolved key of a scene by its --set name: 1 and *v, else 0. */
int sweep_value(const fib_scene *s, const char *key, fib_scene_value *v);

/* The equivalent vm = 1 values of a scene run at flow.vm = alpha > 0
 * (doc/model.md section 1): velocities (flow.vm, flow.shear_rate) and forces
 * (fiber.k, fiber.A, channel.repulsion, and fiber.K.*) divided by alpha, times
 * (run.t_end, run.dt_out) multiplied by alpha, chosen by the keys' units.
 * Keys are "equivalent.<key>".  Returns the number written to eq[0..max), 0
 * when vm <= 0 (no equivalent). */
typedef struct sweep_equiv {
  char key[80];
  double x;
} sweep_equiv;
size_t sweep_equivalent(const fib_scene *s, sweep_equiv *eq, size_t max);

/* A validated copy of s with its equivalent vm = 1 values set (for tests and
 * users who want to run the equivalent scene).  NULL on failure. */
fib_scene *sweep_equivalent_scene(const fib_scene *s);

#endif
