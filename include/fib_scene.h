/* fib_scene.h -- a scene: fibers, channel, ambient flow, model and run options.
 *
 * A scene is filled from text through one validating, key-based setter
 * (doc/model.md section 10): fib_scene_set(s, "fiber.N", "20", msg, len).  Keys
 * are "section.key" (the section is what precedes the last dot, so
 * "fiber.2.z0" is key z0 of section fiber.2).  Defaults are the seed's standard
 * run.  fib_scene_set checks the type and range of one value; fib_scene_validate
 * checks what depends on several keys (geometry, flow vs walls, the rung's
 * applicability) and resolves model.rung = auto.
 *
 * Fields of struct fib_scene are readable by the caller; change them only
 * through fib_scene_set so that every value stays validated.
 * Units: d, v_m, d/v_m, f0.
 */
#ifndef FIB_SCENE_H
#define FIB_SCENE_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FIB_BEAD_RADIUS 0.5 /* a = d/2 */
#define FIB_WORD_MAX 32
#define FIB_PATH_MAX 1024
/* Most keys all registered rungs may declare together (fib_rung_key). */
#define FIB_RUNG_KEYS_MAX 16

/* Range flags of a numeric key: which of lo/hi apply, closed or open. */
#define FIB_RANGE_GE 0x1u /* value >= lo */
#define FIB_RANGE_GT 0x2u /* value > lo */
#define FIB_RANGE_LE 0x4u /* value <= hi */
#define FIB_RANGE_LT 0x8u /* value < hi */

/* One fiber's parameters and straight initial placement. */
typedef struct fib_fiber_spec {
  long N;                 /* beads, >= 2 */
  double k, l0, A_bend;   /* stretching f0/d, rest bond d, bending f0 d^2 */
  double x0, y0, z0;      /* centre of the initial straight fiber, d */
  double tilt, azimuth;   /* rad: axis above x in the x-z plane; rotation about z */
  char initial[FIB_PATH_MAX]; /* fiber.initial: "none" or the file of the initial beads */
  unsigned long set_mask; /* bit i set: key i of the fiber table given explicitly */
  /* [3 N] the beads read from `initial` by fib_scene_validate (lab frame, d),
   * owned by the scene; NULL for a straight fiber (initial = none).  Then
   * x0, y0, z0, tilt and azimuth are not used. */
  double *init_r;
} fib_fiber_spec;

typedef struct fib_scene {
  size_t n_fibers;        /* >= 1; fibers 2.. inherit unset keys from fiber 1 */
  fib_fiber_spec *fiber;  /* [n_fibers], owned by the scene */
  double h;               /* channel.h, d */
  long walls;             /* channel.walls: 0, 1 (z = 0) or 2 (z = 0 and z = h) */
  double repulsion;       /* channel.repulsion: bead-wall repulsion strength, f0 (0: off) */
  double repulsion_range; /* channel.repulsion_range: gap below which it acts, d */
  char flow_type[FIB_WORD_MAX];   /* flow.type */
  double vm, shear_rate;          /* flow.vm, flow.shear_rate */
  char rung[FIB_WORD_MAX];        /* model.rung as given ("auto" or a name) */
  char rung_resolved[FIB_WORD_MAX]; /* after fib_scene_validate: the rung that runs */
  char planar[FIB_WORD_MAX];      /* model.planar: auto | off */
  char output_at[FIB_WORD_MAX];   /* run.output_at: interpolate | steps */
  /* The keys the rungs declare (fib_mobility_type.keys, e.g. model.lub_cutoff),
   * every registered rung's in registry order; ints are stored as doubles
   * (exact to 2^53).  Read them by name with fib_scene_get. */
  double rung_value[FIB_RUNG_KEYS_MAX];
  double t_end, dt_out;           /* run.t_end, run.dt_out, d/v_m */
  char stepper[FIB_WORD_MAX];     /* run.stepper: a GSL odeiv2 name */
  char jacobian[FIB_WORD_MAX];    /* run.jacobian: frozen | fd (implicit steppers) */
  double rtol, atol;              /* run.rtol, run.atol */
  long max_flips, max_steps;      /* run.max_flips, run.max_steps (0: none) */
  double max_wall_s;              /* run.max_wall_s, s (0: none) */
  long threads;                   /* run.threads: pair-pass threads (0: automatic) */
  double min_center_distance;     /* run.min_center_distance, d */
  char output_file[FIB_PATH_MAX]; /* output.file */
} fib_scene;

/* Kinds of scene values. */
typedef enum fib_value_kind { FIB_VALUE_INT, FIB_VALUE_REAL, FIB_VALUE_WORD } fib_value_kind;

/* One resolved scene key, as returned by fib_scene_value_at. */
typedef struct fib_scene_value {
  char key[64];           /* the --set name, e.g. "fiber.N", "fiber.2.z0" */
  fib_value_kind kind;
  long i;                 /* FIB_VALUE_INT */
  double x;               /* FIB_VALUE_REAL */
  const char *s;          /* FIB_VALUE_WORD; points into the scene */
  const char *unit;       /* "d", "d/v_m", "f0/d", "1", ... */
} fib_scene_value;

/* Describes one key of the scene table (for --help, README, tests). */
typedef struct fib_scene_keyinfo {
  const char *key;         /* "fiber.N", "run.rtol", ...; fiber keys also exist as fiber.K.* */
  fib_value_kind kind;
  const char *def;         /* default as text */
  const char *valid;       /* valid range in words */
  const char *unit;
  const char *meaning;
} fib_scene_keyinfo;

/* A scene key a rung declares and owns (libxc-style parameter table: the
 * rung's file lists them in fib_mobility_type.keys, NULL-terminated by
 * key == NULL).  The scene treats them as its own keys: same setter, range
 * messages, defaults, listings.  They belong to section model and are listed
 * after its other keys (model.rung, model.planar), rung by rung in registry
 * order.  Every scene accepts the keys of every registered rung, whichever
 * rung runs; the rung reads them in its configure operation. */
typedef struct fib_rung_key {
  const char *key;     /* "model.<name>", unique among all keys */
  fib_value_kind kind; /* FIB_VALUE_REAL or FIB_VALUE_INT */
  const char *def;     /* default as text (parsed like a set value) */
  unsigned range;      /* FIB_RANGE_* flags on lo, hi (0: any finite value) */
  double lo, hi;
  const char *valid;   /* the range in words; reads after "must be" */
  const char *unit;
  const char *meaning; /* "rung: ..." for --help and the README */
} fib_rung_key;

/* Allocate a scene holding the defaults (one fiber).  NULL when out of memory,
 * or when the rungs' key tables are malformed (a key outside section model, a
 * duplicate name, a word kind, a default out of its range, more than
 * FIB_RUNG_KEYS_MAX keys; tests/check_mobility.c checks every registered
 * rung).  The first call of a function of this header that reads the key
 * table builds it once from the registry (static storage; the library starts no
 * threads, so a threaded caller makes that first call before starting its
 * threads). */
fib_scene *fib_scene_alloc(void);

/* Free a scene; NULL does nothing. */
void fib_scene_free(fib_scene *s);

/* Deep copy (for sweeps); NULL when out of memory. */
fib_scene *fib_scene_clone(const fib_scene *s);

/* Set key `key` (e.g. "fiber.N", "fiber.2.z0", "run.rtol") from text `value`.
 * Checks that the key exists, that value parses completely as the key's type and
 * lies in its valid range.  On error the scene is unchanged and msg[0..len)
 * names the key and the value.  Statuses: FIB_SUCCESS, FIB_EKEY (unknown section
 * or key), FIB_EVALUE (malformed), FIB_ERANGE, FIB_ENAME (unknown word, e.g.
 * flow.type = swirl), FIB_ENOMEM. */
int fib_scene_set(fib_scene *s, const char *key, const char *value, char *msg, size_t len);

/* Whole-scene checks, run after every set and before a run: fiber indices have
 * no gaps, every initial bead centre lies within [a, h - a] where walls bound it,
 * initial fibers do not overlap (centre distance < 2a between beads of
 * different fibers), the flow fits the walls, t_end/dt_out are consistent, the
 * stepper exists, the rung exists and accepts the scene.  Resolves
 * model.rung = auto into s->rung_resolved.  On error, bad_key[0..klen) (if not
 * NULL) receives the --set name of the offending key (e.g. "fiber.2.z0"), so a
 * caller can say where it was given, and msg says why.  Statuses: FIB_SUCCESS,
 * FIB_EKEY (a gap in the fiber numbering: fiber.3.* without fiber.2.*),
 * FIB_ERANGE, FIB_EGEOMETRY, FIB_ENAME, FIB_EREFUSED. */
int fib_scene_validate(fib_scene *s, char *bad_key, size_t klen, char *msg, size_t len);

/* Number of resolved key/value pairs of this scene (depends on n_fibers). */
size_t fib_scene_value_count(const fib_scene *s);

/* The idx-th resolved key/value (0 <= idx < count), in a stable order (the
 * order of the key table in lib/scene.c, the README's scene-key table and
 * fibflow --help (doc/model.md section 10), fibers 2.. after fiber 1).
 * FIB_ERANGE past the end.  v->s points into the scene. */
int fib_scene_value_at(const fib_scene *s, size_t idx, fib_scene_value *v);

/* The resolved value of key `key` (a --set name, as listed by
 * fib_scene_value_at) into *v; v->s points into the scene.  FIB_SUCCESS,
 * FIB_EKEY (no such key in this scene), FIB_EINVAL (NULL argument).  Rungs read
 * their keys this way.  Does not allocate. */
int fib_scene_get(const fib_scene *s, const char *key, fib_scene_value *v);

/* The key table, the rungs' keys included: NULL-terminated (key == NULL) array,
 * static storage (see fib_scene_alloc on when it is built). */
const fib_scene_keyinfo *fib_scene_keys(void);

/* 1 when every initial bead lies exactly in the plane y = 0 (y0 = 0 and azimuth
 * 0 or pi for every fiber, or a vertical fiber): with flows along x and walls
 * normal to z the motion then stays in that plane (y -> -y symmetry). */
int fib_scene_is_planar(const fib_scene *s);

/* Total beads of all fibers, and the first global bead index of fiber f. */
size_t fib_scene_beads(const fib_scene *s);
size_t fib_scene_first_bead(const fib_scene *s, size_t f);

/* Initial positions of all beads, r[3 * fib_scene_beads(s)]: those read from
 * fiber.initial (after fib_scene_validate), else the straight fiber, bead i
 * (1..N) at centre + s_i (cos tilt cos az, cos tilt sin az, sin tilt),
 * s_i = (i - (N+1)/2) l0. */
void fib_scene_initial_positions(const fib_scene *s, double *r);

/* Read the initial beads of fiber `fiber` (0-based) from `spec`, the value of
 * fiber.initial (README "Scene keys"):
 *   FILE.h5 or FILE.h5:FRAME  a fibflow output (H5MD): frame FRAME (0-based;
 *       negative counts from the end; default the last) of
 *       /particles/fiber/position; a file with one fiber gives its beads to
 *       every fiber that names it, a file with several gives fiber K its
 *       fiber K;
 *   any other FILE            text, one bead per line: "x y z" (three
 *       decimal numbers, d, blanks or tabs between), '#' starts a comment,
 *       blank lines are skipped; at least 2 beads.
 * *r (malloc'd, [3 *n], the caller frees) and *n on success.  Statuses:
 * FIB_EIO (cannot read), FIB_EVALUE (malformed: msg names the line and its
 * text, or the frame), FIB_ERANGE (a frame out of range, too few or too many
 * beads, consecutive beads at one place), FIB_ENOMEM.  msg is the reason
 * alone (the caller names the key). */
int fib_scene_read_beads(const char *spec, size_t fiber, double **r, size_t *n, char *msg, size_t len);

#ifdef __cplusplus
}
#endif

#endif
