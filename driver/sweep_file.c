/* sweep_file.c -- the sweep file, rank 0 only: claiming and creating or
 * reopening OUT.h5 (--resume: checks the sweep text, verifies complete runs,
 * deletes incomplete ones), writing one received run under /runs/<id>
 * through the library's writer, /summary, and closing.  HDF5 helpers of its
 * own for the attributes and columns it reads and writes. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sweep_prog.h"

/* ---- HDF5 helpers (rank 0) -------------------------------------------------- */

static int get_attr(hid_t obj, const char *name, hid_t mt, void *v) {
  if (H5Aexists(obj, name) <= 0) return -1;
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return -1;
  int rc = H5Aread(a, mt, v) < 0 ? -1 : 0;
  H5Aclose(a);
  return rc;
}

/* A fixed-length string attribute into buf[len] (truncated). */
static int get_str(hid_t obj, const char *name, char *buf, size_t len) {
  buf[0] = '\0';
  if (H5Aexists(obj, name) <= 0) return -1;
  hid_t a = H5Aopen(obj, name, H5P_DEFAULT), ft = -1, mt = -1;
  int rc = -1;
  if (a < 0) return -1;
  if ((ft = H5Aget_type(a)) < 0 || H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) != 0)
    goto out;
  size_t n = H5Tget_size(ft);
  char *tmp = malloc(n + 1);
  if (!tmp) goto out;
  if ((mt = fib_h5_string_type(n, 0)) >= 0 && H5Aread(a, mt, tmp) >= 0) {
    tmp[n] = '\0';
    snprintf(buf, len, "%s", tmp);
    rc = 0;
  }
  free(tmp);
out:
  if (mt >= 0) H5Tclose(mt);
  if (ft >= 0) H5Tclose(ft);
  H5Aclose(a);
  return rc;
}

static hid_t dcpl_plain(void) {
  hid_t p = H5Pcreate(H5P_DATASET_CREATE);
  if (p >= 0 && H5Pset_obj_track_times(p, 0) < 0) {
    H5Pclose(p);
    return -1;
  }
  return p;
}

/* A scalar fixed-length UTF-8 string dataset (the sweep text: no size limit). */
static int put_text(hid_t loc, const char *name, const char *s) {
  int rc = -1;
  hid_t t = fib_h5_string_type(strlen(s) + 1, 1), sp = H5Screate(H5S_SCALAR), p = dcpl_plain(), d = -1;
  if (t >= 0 && sp >= 0 && p >= 0 &&
      (d = H5Dcreate2(loc, name, t, sp, H5P_DEFAULT, p, H5P_DEFAULT)) >= 0)
    rc = H5Dwrite(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, s) < 0 ? -1 : 0;
  if (d >= 0) H5Dclose(d);
  if (p >= 0) H5Pclose(p);
  if (sp >= 0) H5Sclose(sp);
  if (t >= 0) H5Tclose(t);
  return rc;
}

static char *get_text(hid_t loc, const char *name) {
  if (H5Lexists(loc, name, H5P_DEFAULT) <= 0) return NULL;
  hid_t d = H5Dopen2(loc, name, H5P_DEFAULT), ft = -1, mt = -1;
  char *s = NULL;
  if (d < 0) return NULL;
  if ((ft = H5Dget_type(d)) >= 0 && H5Tget_class(ft) == H5T_STRING && H5Tis_variable_str(ft) == 0) {
    size_t n = H5Tget_size(ft);
    if ((s = malloc(n + 1)) && (mt = fib_h5_string_type(n, 1)) >= 0 &&
        H5Dread(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, s) >= 0) {
      s[n] = '\0';
    } else {
      free(s);
      s = NULL;
    }
  }
  if (mt >= 0) H5Tclose(mt);
  if (ft >= 0) H5Tclose(ft);
  H5Dclose(d);
  return s;
}

/* A 1-D dataset of n rows written at once, with its unit in the attribute the
 * trajectories use (FIB_H5_UNIT_ATTR; "1" dimensionless, "" a text column), so
 * a /summary column can be read, plotted or tabulated without knowing the key. */
static int put_column(hid_t g, const char *name, const char *unit, hid_t ft, hid_t mt, size_t n,
                      const void *v) {
  hsize_t dims = n;
  int rc = -1;
  hid_t sp = H5Screate_simple(1, &dims, NULL), p = dcpl_plain(), d = -1;
  if (sp >= 0 && p >= 0 && (d = H5Dcreate2(g, name, ft, sp, H5P_DEFAULT, p, H5P_DEFAULT)) >= 0)
    rc = H5Dwrite(d, mt, H5S_ALL, H5S_ALL, H5P_DEFAULT, v) < 0 ||
                 fib_h5_attr_str(d, FIB_H5_UNIT_ATTR, unit, 0) < 0
             ? -1
             : 0;
  if (d >= 0) H5Dclose(d);
  if (p >= 0) H5Pclose(p);
  if (sp >= 0) H5Sclose(sp);
  return rc;
}

/* Fixed-width string column: width = longest + 1. */
static int put_column_str(hid_t g, const char *name, char *const *s, size_t n) {
  size_t w = 2;
  for (size_t i = 0; i < n; i++)
    if (strlen(s[i]) + 1 > w) w = strlen(s[i]) + 1;
  char *buf = calloc(n, w);
  if (!buf) return -1;
  for (size_t i = 0; i < n; i++) memcpy(buf + i * w, s[i], strlen(s[i]));
  hid_t t = fib_h5_string_type(w, 0);
  int rc = t < 0 ? -1 : put_column(g, name, "", t, t, n, buf);
  if (t >= 0) H5Tclose(t);
  free(buf);
  return rc;
}

/* Innermost HDF5 error description. */
static herr_t reason_cb(unsigned n, const H5E_error2_t *e, void *data) {
  if (n == 0 && e && e->desc) snprintf(data, 160, "%s", e->desc);
  return 0;
}
static const char *h5_reason_stack(char *buf) {
  buf[0] = '\0';
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, reason_cb, buf);
  H5Eclear2(H5E_DEFAULT);
  return buf[0] ? buf : "HDF5 error";
}

/* The reason of the last HDF5 failure on the sweep file: the errno of a
 * failed write when the guard driver saw one (fib_h5_fapl), else HDF5's. */
static hid_t g_file = H5I_INVALID_HID;
static const char *h5_reason(char *buf) {
  int e = g_file >= 0 ? fib_h5_file_errno(g_file) : 0;
  if (!e) return h5_reason_stack(buf);
  H5Eclear2(H5E_DEFAULT);
  snprintf(buf, 160, "%s (errno %d)", strerror(e), e);
  return buf;
}

/* ---- the sweep file (rank 0) ------------------------------------------------- */


typedef struct id_row {
  const char *id;
  size_t run;
} id_row;

static int by_id(const void *a, const void *b) {
  return strcmp(((const id_row *)a)->id, ((const id_row *)b)->id);
}

/* Runs of the file: mark complete ones done; delete incomplete ones when
 * `clean`; a group that is no run of this sweep is an error (exit 2). */
static int scan_runs(outfile *o, const sweep *sw, int clean, char *msg, size_t len) {
  size_t n = sweep_runs(sw);
  id_row *ids = malloc(n * sizeof *ids);
  if (!ids) return fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
  for (size_t r = 0; r < n; r++) ids[r] = (id_row){sweep_id(sw, r), r};
  qsort(ids, n, sizeof *ids, by_id);
  H5G_info_t info;
  char why[160];
  int st = FIB_SUCCESS;
  if (H5Gget_info(o->runs, &info) < 0) {
    free(ids);
    return fib_error_raise(FIB_EIO, msg, len, "%s: cannot read /runs: %s", o->path, h5_reason(why));
  }
  /* Names first: deleting while iterating by index would skip entries. */
  size_t nl = (size_t)info.nlinks;
  char (*names)[64] = calloc(nl ? nl : 1, sizeof *names);
  if (!names) st = fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
  for (size_t i = 0; i < nl && !st; i++)
    if (H5Lget_name_by_idx(o->runs, ".", H5_INDEX_NAME, H5_ITER_INC, (hsize_t)i, names[i],
                           sizeof names[i], H5P_DEFAULT) < 0)
      st = fib_error_raise(FIB_EIO, msg, len, "%s: cannot read /runs: %s", o->path, h5_reason(why));
  for (size_t i = 0; i < nl && !st; i++) {
    id_row key = {names[i], 0};
    id_row *hit = bsearch(&key, ids, n, sizeof *ids, by_id);
    if (!hit) {
      st = fib_error_raise(FIB_EVALUE, msg, len,
                           "%s: /runs/%s is not a run of this sweep (written by another "
                           "fibflow version?): not resuming",
                           o->path, names[i]);
      break;
    }
    int32_t complete = 0;
    hid_t g = H5Gopen2(o->runs, names[i], H5P_DEFAULT);
    if (g >= 0) {
      if (get_attr(g, "complete", H5T_NATIVE_INT32, &complete) < 0) complete = 0;
      H5Gclose(g);
    }
    H5Eclear2(H5E_DEFAULT);
    if (complete == 1) {
      /* Trust complete = 1 only if every dataset still reads back: the
       * Fletcher32 checksums (fib_h5_verify) find damaged chunks. */
      char vmsg[512] = "";
      hid_t vg = H5Gopen2(o->runs, names[i], H5P_DEFAULT);
      int vst = vg >= 0 ? fib_h5_verify(vg, vmsg, sizeof vmsg) : FIB_EIO;
      if (vg >= 0) H5Gclose(vg);
      H5Eclear2(H5E_DEFAULT);
      if (vst == FIB_SUCCESS) {
        o->done[hit->run] = 1;
        continue;
      }
      if (vst == FIB_ENOMEM) {
        st = fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
        break;
      }
      char q[512];
      driver_say(0, PROG ": run %zu (%s) in %s is damaged (%s): %s", hit->run + 1, names[i],
                 o->path, fib_output_quote(vmsg, q, sizeof q),
                 clean ? "it is computed again" : "--resume computes it again");
    }
    if (clean && H5Ldelete(o->runs, names[i], H5P_DEFAULT) < 0)
      st = fib_error_raise(FIB_EIO, msg, len, "%s: cannot delete incomplete /runs/%s: %s",
                           o->path, names[i], h5_reason(why));
  }
  free(names);
  free(ids);
  return st;
}

static uint64_t text_hash(const char *text) {
  return sweep_fnv1a(SWEEP_FNV_OFFSET, text, strlen(text));
}

static char *keys_text(const sweep *sw, int zipped_only) {
  size_t n = 1;
  for (size_t k = 0; k < sweep_keys(sw); k++) n += strlen(sweep_key(sw, k)) + 2;
  char *s = malloc(n);
  if (!s) return NULL;
  s[0] = '\0';
  for (size_t k = 0; k < sweep_keys(sw); k++) {
    if (zipped_only && !sweep_key_zipped(sw, k)) continue;
    if (s[0]) strcat(s, ", ");
    strcat(s, sweep_key(sw, k));
  }
  return s;
}

/* Open (resume) or create OUT.h5.  Exit codes 0, 1, 2 with msg.  Unless
 * read_only, OUT.h5 is claimed first (fib_output.h: the lock beside it, no
 * links or devices, no non-fibflow file without --force) and stays claimed
 * until fs_close_output. */
int fs_open_output(outfile *o, const options *opt, const sweep *sw, const char *text,
                       int read_only, char *msg, size_t len) {
  char why[160];
  struct stat sb;
  int exists = stat(o->path, &sb) == 0;
  if (exists && S_ISDIR(sb.st_mode)) {
    fib_error_raise(FIB_EIO, msg, len, "%s: is a directory", o->path);
    return EXIT_BAD_INPUT;
  }
  if (!read_only) {
    int st;
    o->claim = fib_output_claim(o->path, FIB_OUTPUT_IN_PLACE | (opt->force ? FIB_OUTPUT_FORCE : 0),
                                &st, msg, len);
    if (!o->claim) return driver_exit_code(st);
    exists = fib_output_existed(o->claim);
  }
  if (exists && !opt->resume && !read_only) {
    if (!opt->force) {
      fib_error_raise(FIB_EIO, msg, len,
                      "%s: exists: continue the sweep it holds with --resume, remove it, or "
                      "replace it with --force", o->path);
      return EXIT_BAD_INPUT;
    }
    if (unlink(o->path) != 0) {
      fib_error_raise(FIB_EIO, msg, len, "%s: cannot remove it: %s", o->path, strerror(errno));
      return EXIT_BAD_INPUT;
    }
    exists = 0;
  }
  /* The guard driver: a full disk leaves the file as its last flush (after the
   * last complete run) and cannot crash HDF5's exit handler (fib_h5.h). */
  hid_t fapl = fib_h5_fapl(), fcpl = H5Pcreate(H5P_FILE_CREATE);
  int code = 0;
  if (fapl < 0 || fcpl < 0 || H5Pset_obj_track_times(fcpl, 0) < 0 || (o->gcpl = H5Pcreate(H5P_GROUP_CREATE)) < 0 ||
      H5Pset_obj_track_times(o->gcpl, 0) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: HDF5 property lists: %s", o->path, h5_reason(why));
    code = EXIT_INTERNAL;
    goto out;
  }
  if (exists) {
    o->file = H5Fopen(o->path, read_only ? H5F_ACC_RDONLY : H5F_ACC_RDWR, fapl);
    g_file = o->file;
    if (o->file < 0) {
      fib_error_raise(FIB_EIO, msg, len,
                      "%s: cannot open%s: %s (not an HDF5 file, or a running sweep holds it)",
                      o->path, read_only ? "" : " for --resume", h5_reason(why));
      code = EXIT_BAD_INPUT;
      goto out;
    }
    char *old = NULL;
    hid_t g = H5Lexists(o->file, "sweep", H5P_DEFAULT) > 0 ? H5Gopen2(o->file, "sweep", H5P_DEFAULT) : -1;
    if (g >= 0) old = get_text(g, "sweep_text");
    if (!old) {
      fib_error_raise(FIB_EVALUE, msg, len, "%s: not a fibflow-sweep file (no /sweep/sweep_text)",
                      o->path);
      code = EXIT_BAD_INPUT;
    } else if (strcmp(old, text) != 0) {
      char h1[SWEEP_ID_LEN], h2[SWEEP_ID_LEN];
      sweep_hex(text_hash(old), h1);
      sweep_hex(text_hash(text), h2);
      fib_error_raise(FIB_EVALUE, msg, len,
                      "%s: made from a different sweep text (hash %s; %s has %s): not resuming",
                      o->path, h1, opt->sweep_file, h2);
      code = EXIT_BAD_INPUT;
    }
    free(old);
    if (!code && !read_only) {
      /* The sweep is being continued: it is no longer complete. */
      if (H5Aexists(g, "complete") > 0 && H5Adelete(g, "complete") < 0) code = EXIT_INTERNAL;
    }
    if (g >= 0) H5Gclose(g);
    H5Eclear2(H5E_DEFAULT);
    if (code) goto out;
    if ((o->runs = H5Gopen2(o->file, "runs", H5P_DEFAULT)) < 0) {
      fib_error_raise(FIB_EVALUE, msg, len, "%s: not a fibflow-sweep file (no /runs)", o->path);
      code = EXIT_BAD_INPUT;
      goto out;
    }
    int st = scan_runs(o, sw, !read_only, msg, len);
    if (st) {
      code = driver_exit_code(st);
      goto out;
    }
    if (!read_only && H5Lexists(o->file, "summary", H5P_DEFAULT) > 0 &&
        H5Ldelete(o->file, "summary", H5P_DEFAULT) < 0) {
      fib_error_raise(FIB_EIO, msg, len, "%s: cannot delete /summary: %s", o->path, h5_reason(why));
      code = EXIT_INTERNAL;
      goto out;
    }
    if (!read_only && H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0) {
      fib_error_raise(FIB_EIO, msg, len, "%s: flush: %s", o->path, h5_reason(why));
      code = EXIT_INTERNAL;
    }
    goto out;
  }
  if (read_only) goto out; /* a dry run without a file: nothing is done */
  o->file = H5Fcreate(o->path, H5F_ACC_EXCL, fcpl, fapl);
  g_file = o->file;
  if (o->file < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: cannot create: %s", o->path, h5_reason(why));
    code = EXIT_BAD_INPUT;
    goto out;
  }
  {
    char hash[SWEEP_ID_LEN];
    sweep_hex(text_hash(text), hash);
    char *keys = keys_text(sw, 0), *zip = keys_text(sw, 1);
    hid_t g = H5Gcreate2(o->file, "sweep", H5P_DEFAULT, o->gcpl, H5P_DEFAULT);
    int bad = !keys || !zip || g < 0 || put_text(g, "sweep_text", text) < 0 ||
              fib_h5_attr_str(g, "sweep_hash", hash, 0) < 0 ||
              fib_h5_attr_i64(g, "n_runs", (long long)sweep_runs(sw)) < 0 ||
              fib_h5_attr_str(g, "keys", keys, 0) < 0 || fib_h5_attr_str(g, "zip_keys", zip, 0) < 0;
    free(keys);
    free(zip);
    if (g >= 0) H5Gclose(g);
    if (!bad) bad = (o->runs = H5Gcreate2(o->file, "runs", H5P_DEFAULT, o->gcpl, H5P_DEFAULT)) < 0;
    if (!bad) bad = H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0;
    if (bad) {
      fib_error_raise(FIB_EIO, msg, len, "%s: cannot write: %s", o->path, h5_reason(why));
      code = EXIT_INTERNAL;
    }
  }
out:
  if (fapl >= 0) H5Pclose(fapl);
  if (fcpl >= 0) H5Pclose(fcpl);
  return code;
}

/* Flush, close every id, then the file (in that order: the guard driver makes
 * the closes succeed after a failed write, so no id is left for HDF5's exit
 * handler), fsync, release the claim.  -1 if a write failed (why: errno text). */
int fs_close_output(outfile *o, char *why) {
  int rc = 0;
  why[0] = '\0';
  if (o->file >= 0 && o->claim && H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0) {
    h5_reason(why);
    rc = -1;
  }
  if (o->file >= 0 && o->claim && fib_h5_file_errno(o->file)) {
    if (!rc) h5_reason(why);
    rc = -1;
  }
  if (o->runs >= 0 && H5Gclose(o->runs) < 0) rc = -1;
  if (o->gcpl >= 0 && H5Pclose(o->gcpl) < 0) rc = -1;
  if (o->file >= 0 && H5Fclose(o->file) < 0) rc = -1;
  if (rc && !why[0]) h5_reason_stack(why);
  o->runs = o->gcpl = o->file = g_file = H5I_INVALID_HID;
  if (o->claim) {
    char cmsg[512];
    if (!rc && fib_output_commit(o->claim, cmsg, sizeof cmsg) != FIB_SUCCESS) {
      snprintf(why, 160, "%.150s", cmsg);
      rc = -1;
    }
    fib_output_free(o->claim);
    o->claim = NULL;
  }
  return rc;
}

/* Write one received run under /runs/<id>; 0 or -1 with msg. */
int fs_write_run(outfile *o, const sweep *sw, const result *R, const char *text,
                     const char *command_line, char *msg, size_t len) {
  size_t run = (size_t)R->run;
  const fib_scene *s = sweep_scene(sw, run);
  const char *id = sweep_id(sw, run);
  char why[160], fmsg[1024] = "";
  int rc = -1;
  /* The run's input: the sweep text and the values of this run. */
  size_t tn = strlen(text) + 256;
  for (size_t k = 0; k < sweep_keys(sw); k++)
    tn += strlen(sweep_key(sw, k)) + strlen(sweep_item(sw, run, k)) + 8;
  char *scene_text = malloc(tn);
  if (!scene_text) {
    fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
    return -1;
  }
  size_t used = (size_t)snprintf(scene_text, tn, "%s%s; fibflow-sweep: run %zu of %zu, id %s\n",
                                 text, text[0] && text[strlen(text) - 1] != '\n' ? "\n" : "",
                                 run + 1, sweep_runs(sw), id);
  for (size_t k = 0; k < sweep_keys(sw); k++)
    used += (size_t)snprintf(scene_text + used, tn - used, "--set %s=%s\n", sweep_key(sw, k),
                             sweep_item(sw, run, k));
  /* The run's scene as a runnable INI; its output.file is ID.h5 (the
   * scene's is its group /runs/ID): what fibflow --replay SWEEP.h5 --run ID
   * writes without -o, the same whatever the sweep file is called. */
  char own[SWEEP_ID_LEN + 4];
  snprintf(own, sizeof own, "%s.h5", id);
  char *resolved = fib_ini_resolved_text(s, "fibflow-sweep: the resolved scene of this run", own);
  if (!resolved) {
    free(scene_text);
    fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
    return -1;
  }
  fib_provenance prov = {command_line, resolved, scene_text};
  hid_t g = -1, par = -1, pv = -1;
  fib_h5 *w = NULL;
  if (H5Lexists(o->runs, id, H5P_DEFAULT) > 0 && H5Ldelete(o->runs, id, H5P_DEFAULT) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: cannot replace /runs/%s: %s", o->path, id, h5_reason(why));
    goto out;
  }
  if ((g = H5Gcreate2(o->runs, id, H5P_DEFAULT, o->gcpl, H5P_DEFAULT)) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: cannot create /runs/%s: %s", o->path, id, h5_reason(why));
    goto out;
  }
  int st;
  if (!(w = fib_h5_create_in(g, s, &prov, &st, fmsg, sizeof fmsg))) {
    fib_error_raise(FIB_EIO, msg, len, "%s", fmsg);
    goto out;
  }
  const record *rec = &R->rec;
  size_t nr = 3 * rec->n_beads, no = FIB_OBS_COUNT * rec->n_fibers;
  for (size_t f = 0; f < rec->n_frames; f++) {
    fib_frame fr = {(long)rec->step[f], rec->t[f], rec->n_beads, rec->n_fibers,
                    rec->r + f * nr, rec->obs + f * no};
    if (fib_h5_frame(w, &fr)) {
      fib_h5_close(w, fmsg, sizeof fmsg);
      w = NULL;
      fib_error_raise(FIB_EIO, msg, len, "%s", fmsg[0] ? fmsg : "cannot write a frame");
      goto out;
    }
  }
  if (fib_h5_finish(w, &R->sum, fmsg, sizeof fmsg)) {
    fib_h5_close(w, NULL, 0);
    w = NULL;
    fib_error_raise(FIB_EIO, msg, len, "%s", fmsg);
    goto out;
  }
  st = fib_h5_close(w, fmsg, sizeof fmsg);
  w = NULL;
  if (st) {
    fib_error_raise(FIB_EIO, msg, len, "%s", fmsg);
    goto out;
  }
  /* The vm = 1 equivalent, and who computed the run (provenance). */
  sweep_equiv eq[SWEEP_EQUIV_MAX];
  size_t ne = sweep_equivalent(s, eq, SWEEP_EQUIV_MAX);
  if ((par = H5Gopen2(g, "parameters", H5P_DEFAULT)) < 0 ||
      (pv = H5Gopen2(par, "provenance", H5P_DEFAULT)) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: /runs/%s/parameters: %s", o->path, id, h5_reason(why));
    goto out;
  }
  for (size_t i = 0; i < ne; i++)
    if (fib_h5_attr_f64(par, eq[i].key, eq[i].x) < 0) {
      fib_error_raise(FIB_EIO, msg, len, "%s: /runs/%s/parameters: %s", o->path, id, h5_reason(why));
      goto out;
    }
  if (fib_h5_attr_i32(pv, "sweep_rank", R->rank) < 0 || fib_h5_attr_str(pv, "sweep_host", R->host, 0) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: /runs/%s provenance: %s", o->path, id, h5_reason(why));
    goto out;
  }
  /* Last: complete = 1 (not for an fs_interrupted run, which --resume redoes). */
  if (R->sum.end != FIB_END_INTERRUPTED && fib_h5_attr_i32(g, "complete", 1) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: /runs/%s complete: %s", o->path, id, h5_reason(why));
    goto out;
  }
  if (H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: flush: %s", o->path, h5_reason(why));
    goto out;
  }
  if (R->sum.end != FIB_END_INTERRUPTED) o->done[run] = 1;
  rc = 0;
out:
  if (w) fib_h5_close(w, NULL, 0);
  if (pv >= 0) H5Gclose(pv);
  if (par >= 0) H5Gclose(par);
  if (g >= 0) H5Gclose(g);
  free(scene_text);
  free(resolved);
  return rc;
}

/* /summary, read back from the runs in the file (so it also covers the runs of
 * earlier, resumed jobs), rows in run order; /sweep complete = 1 if all are. */
int fs_write_summary(outfile *o, const sweep *sw, size_t *n_complete, size_t *n_failed,
                         char *msg, size_t len) {
  size_t n = sweep_runs(sw), nk = sweep_keys(sw);
  char why[160];
  int rc = -1;
  double *col_d[6];
  int64_t *n_flips = calloc(n, sizeof *n_flips), *n_rhs = calloc(n, sizeof *n_rhs);
  double *cpu = calloc(n, sizeof *cpu);
  char **status = calloc(n, sizeof *status), **ids = calloc(n, sizeof *ids);
  hid_t sg = -1;
  int oom = !n_flips || !n_rhs || !cpu || !status || !ids;
  for (int c = 0; c < 6; c++) oom |= !(col_d[c] = calloc(n, sizeof(double)));
  if (oom) {
    fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
    goto out;
  }
  *n_complete = *n_failed = 0;
  for (size_t r = 0; r < n; r++) {
    const char *id = sweep_id(sw, r);
    char st[64] = "not-run";
    for (int c = 0; c < 6; c++) col_d[c][r] = NAN;
    n_flips[r] = 0;
    n_rhs[r] = 0;
    cpu[r] = NAN;
    ids[r] = (char *)id;
    if (H5Lexists(o->runs, id, H5P_DEFAULT) > 0) {
      hid_t g = H5Gopen2(o->runs, id, H5P_DEFAULT), ff = -1, f1 = -1, d = -1;
      if (g >= 0 && (ff = H5Gopen2(g, "fibflow", H5P_DEFAULT)) >= 0) {
        get_str(ff, "status", st, sizeof st);
        get_attr(ff, "n_rhs", H5T_NATIVE_INT64, &n_rhs[r]);
        get_attr(ff, "cpu_s", H5T_NATIVE_DOUBLE, &cpu[r]);
        if (H5Lexists(ff, "fibers", H5P_DEFAULT) > 0 && (f1 = H5Gopen2(ff, "fibers/1", H5P_DEFAULT)) >= 0) {
          get_attr(f1, "dz_per_tau", H5T_NATIVE_DOUBLE, &col_d[2][r]);
          get_attr(f1, "migration_rate", H5T_NATIVE_DOUBLE, &col_d[3][r]);
          get_attr(f1, "lag_rate", H5T_NATIVE_DOUBLE, &col_d[4][r]);
          if ((d = H5Dopen2(f1, "flips", H5P_DEFAULT)) >= 0) {
            hid_t sp = H5Dget_space(d);
            hssize_t m = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : 0;
            n_flips[r] = m > 0 ? (int64_t)m : 0;
            if (sp >= 0) H5Sclose(sp);
            H5Dclose(d);
          }
          if ((d = H5Dopen2(f1, "tau", H5P_DEFAULT)) >= 0) {
            hid_t sp = H5Dget_space(d);
            hssize_t m = sp >= 0 ? H5Sget_simple_extent_npoints(sp) : 0;
            double *tau = m > 0 ? malloc((size_t)m * sizeof *tau) : NULL;
            if (tau && H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, tau) >= 0) {
              col_d[0][r] = tau[0];
              if (m > 1) col_d[1][r] = tau[1];
            }
            free(tau);
            if (sp >= 0) H5Sclose(sp);
            H5Dclose(d);
          }
          H5Gclose(f1);
        }
        H5Gclose(ff);
      }
      if (g >= 0) H5Gclose(g);
      H5Eclear2(H5E_DEFAULT);
    }
    if (!(status[r] = malloc(strlen(st) + 1))) {
      fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
      goto out;
    }
    strcpy(status[r], st);
    if (o->done[r]) {
      (*n_complete)++;
      if (!fib_end_is_normal(fib_end_lookup(st))) (*n_failed)++;
    }
  }
  if ((sg = H5Gcreate2(o->file, "summary", H5P_DEFAULT, o->gcpl, H5P_DEFAULT)) < 0) goto h5err;
  if (put_column_str(sg, "id", ids, n) < 0) goto h5err;
  for (size_t k = 0; k < nk; k++) {
    const char *key = sweep_key(sw, k);
    fib_scene_value v;
    if (!sweep_value(sweep_scene(sw, 0), key, &v)) continue;
    int bad = 0;
    if (v.kind == FIB_VALUE_WORD) {
      char **w = calloc(n, sizeof *w);
      if (!w) goto h5err;
      for (size_t r = 0; r < n; r++) {
        const fib_scene *s = sweep_scene(sw, r);
        sweep_value(s, key, &v);
        w[r] = (char *)(strcmp(key, "model.rung") == 0 && s->rung_resolved[0] ? s->rung_resolved : v.s);
      }
      bad = put_column_str(sg, key, w, n) < 0;
      free(w);
    } else if (v.kind == FIB_VALUE_INT) {
      int64_t *x = malloc(n * sizeof *x);
      if (!x) goto h5err;
      for (size_t r = 0; r < n; r++) x[r] = sweep_value(sweep_scene(sw, r), key, &v) ? v.i : 0;
      bad = put_column(sg, key, v.unit, H5T_STD_I64LE, H5T_NATIVE_INT64, n, x) < 0;
      free(x);
    } else {
      double *x = malloc(n * sizeof *x);
      if (!x) goto h5err;
      for (size_t r = 0; r < n; r++) x[r] = sweep_value(sweep_scene(sw, r), key, &v) ? v.x : NAN;
      bad = put_column(sg, key, v.unit, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, x) < 0;
      free(x);
    }
    if (bad) goto h5err;
  }
  /* dz_per_tau is a mean z_mid step per tumble (d); the two rates are slopes
   * of d against d/v_m, i.e. velocities (v_m); doc/model.md section 6. */
  static const char *const dnames[5] = {"tau1", "tau2", "dz_per_tau", "migration_rate", "lag_rate"};
  static const char *const dunits[5] = {"d/v_m", "d/v_m", "d", "v_m", "v_m"};
  if (put_column_str(sg, "status", status, n) < 0 ||
      put_column(sg, "n_flips", "1", H5T_STD_I64LE, H5T_NATIVE_INT64, n, n_flips) < 0)
    goto h5err;
  for (int c = 0; c < 5; c++)
    if (put_column(sg, dnames[c], dunits[c], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, col_d[c]) < 0)
      goto h5err;
  if (put_column(sg, "n_rhs", "1", H5T_STD_I64LE, H5T_NATIVE_INT64, n, n_rhs) < 0 ||
      put_column(sg, "cpu_s", "s", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, cpu) < 0)
    goto h5err;
  if (*n_complete == n) {
    hid_t g = H5Gopen2(o->file, "sweep", H5P_DEFAULT);
    int bad = g < 0 || fib_h5_attr_i32(g, "complete", 1) < 0;
    if (g >= 0) H5Gclose(g);
    if (bad) goto h5err;
  }
  if (H5Fflush(o->file, H5F_SCOPE_GLOBAL) < 0) goto h5err;
  rc = 0;
  goto out;
h5err:
  fib_error_raise(FIB_EIO, msg, len, "%s: cannot write /summary: %s", o->path, h5_reason(why));
out:
  if (sg >= 0) H5Gclose(sg);
  if (status)
    for (size_t r = 0; r < n; r++) free(status[r]);
  free(status);
  free(ids);
  free(n_flips);
  free(n_rhs);
  free(cpu);
  for (int c = 0; c < 6; c++) free(col_d[c]);
  return rc;
}


static int by_name(const void *a, const void *b) { return strcmp(a, b); }

/* For a streamed --dry-run --resume: the ids of the runs complete in path
 * (complete = 1; not read back: the run itself verifies them), sorted, into
 * *ids (malloc'd, *n of them), after checking that path holds this sweep text.
 * Exit codes 0, 1, 2 with msg. */
int fs_complete_ids(const char *path, const char *text, char (**ids)[SWEEP_ID_LEN], size_t *n,
                    char *msg, size_t len) {
  char why[160];
  *ids = NULL;
  *n = 0;
  hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT), g = -1, runs = -1;
  int code = 0;
  char *old = NULL;
  if (f < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: cannot open: %s", path, h5_reason_stack(why));
    return EXIT_BAD_INPUT;
  }
  if (H5Lexists(f, "sweep", H5P_DEFAULT) > 0 && (g = H5Gopen2(f, "sweep", H5P_DEFAULT)) >= 0)
    old = get_text(g, "sweep_text");
  if (!old || strcmp(old, text) != 0 || (runs = H5Gopen2(f, "runs", H5P_DEFAULT)) < 0) {
    fib_error_raise(FIB_EVALUE, msg, len, "%s: not a file of this sweep (no /runs, or another "
                    "sweep text)", path);
    code = EXIT_BAD_INPUT;
    goto out;
  }
  H5G_info_t info;
  if (H5Gget_info(runs, &info) < 0) {
    fib_error_raise(FIB_EIO, msg, len, "%s: cannot read /runs: %s", path, h5_reason_stack(why));
    code = EXIT_BAD_INPUT;
    goto out;
  }
  *ids = calloc(info.nlinks ? (size_t)info.nlinks : 1, sizeof **ids);
  if (!*ids) {
    fib_error_raise(FIB_ENOMEM, msg, len, PROG ": out of memory");
    code = EXIT_INTERNAL;
    goto out;
  }
  for (hsize_t i = 0; i < info.nlinks; i++) {
    char name[64];
    if (H5Lget_name_by_idx(runs, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name,
                           H5P_DEFAULT) < 0 || strlen(name) != SWEEP_ID_LEN - 1)
      continue;
    int32_t complete = 0;
    hid_t r = H5Gopen2(runs, name, H5P_DEFAULT);
    if (r >= 0) {
      if (get_attr(r, "complete", H5T_NATIVE_INT32, &complete) < 0) complete = 0;
      H5Gclose(r);
    }
    if (complete == 1) memcpy((*ids)[(*n)++], name, SWEEP_ID_LEN);
  }
  qsort(*ids, *n, sizeof **ids, by_name);
out:
  H5Eclear2(H5E_DEFAULT);
  free(old);
  if (runs >= 0) H5Gclose(runs);
  if (g >= 0) H5Gclose(g);
  H5Fclose(f);
  return code;
}
