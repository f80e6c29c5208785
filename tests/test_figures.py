#!/usr/bin/env python3
"""The figure pipeline on a tiny sweep made here: fibflow-sweep -> HDF5 ->
scripts/figures.py -> PNG/PDF/GIF.  Asserts the files exist and are valid images
with non-trivial content, and that the reader returns the swept parameters and
the right array shapes.  Then, on the matplotlib figure objects: a run of two
fibers (the scene has two) draws two curves per figure, labelled "fiber 1" and
"fiber 2", whose data are the file's two columns (read with h5py); axis labels
are mathtext with units and there are no titles; legends name the physical
symbols of every key that differs (a zipped A, k pair: both, by hand); and a
run without a flip (none in the file) gets no shapes figure, with one line
saying so.  Prints "figures: N passed, M failed"."""

import os
import subprocess
import sys
import tempfile

from scripttest import Checks

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "python"))
sys.path.insert(0, os.path.join(ROOT, "scripts"))

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import numpy as np  # noqa: E402

import h5py  # noqa: E402

import fibflow as fh  # noqa: E402
import figures  # noqa: E402  (scripts/figures.py)

BUILD = os.environ.get("BUILD", "build/release")
SWEEP = os.environ.get("FIBFLOW_SWEEP", os.path.join(ROOT, BUILD, "fibflow-sweep"))
FIBFLOW = os.environ.get("FIBFLOW", os.path.join(ROOT, BUILD, "fibflow"))
check = Checks("figures")


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    if p.returncode != 0:
        print("figures: command failed: %s\n%s%s" % (" ".join(cmd), p.stdout, p.stderr))
    return p.returncode


def main():
    with tempfile.TemporaryDirectory() as tmp:
        ini = os.path.join(tmp, "tiny.ini")
        with open(ini, "w") as f:
            f.write("[fiber]\nN = 8\nA = 0.5\n\n[run]\nt_end = 2500\ndt_out = 10\nmax_flips = 4\n"
                    "rtol = 1e-6\n\n[sweep]\nfiber.z0 = 10, 15\n")
        out = os.path.join(tmp, "tiny.h5")
        env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        check(os.path.exists(SWEEP), "no fibflow-sweep at %s" % SWEEP)
        check(run([SWEEP, ini, "-o", out, "--quiet"], env=env) == 0, "the tiny sweep ran")
        figdir = os.path.join(tmp, "fig")
        check(run([sys.executable, os.path.join(ROOT, "scripts", "figures.py"), out, "-o", figdir,
                   "--name", "tiny_", "--shapes", "--gif", "--dx"]) == 0, "figures.py ran")
        for name in ("z_mid", "lag", "dzdx", "dx", "shapes"):
            png = os.path.join(figdir, "tiny_%s.png" % name)
            pdf = os.path.join(figdir, "tiny_%s.pdf" % name)
            check(os.path.exists(png) and open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "%s is a PNG" % png)
            check(os.path.exists(pdf) and open(pdf, "rb").read(5) == b"%PDF-", "%s is a PDF" % pdf)
            if os.path.exists(png):
                img = mpimg.imread(png)
                # non-trivial: more than a blank canvas (curves, text: many distinct pixels)
                check(img.shape[0] > 200 and img.shape[1] > 200 and float(np.std(img[..., :3])) > 0.02,
                      "%s has content" % png)
        gif = os.path.join(figdir, "tiny_run.gif")
        check(os.path.exists(gif) and open(gif, "rb").read(6) in (b"GIF87a", b"GIF89a")
              and os.path.getsize(gif) > 10000, "an animated GIF")
        # The reader: the runs, their swept parameter, shapes.
        with h5py.File(out, "r") as f:
            ids = fh.run_ids(f)
            check(len(ids) == 2, "two runs in the sweep file (%d)" % len(ids))
            z0s = sorted(fh.parameters(f["runs"][i])["fiber.z0"] for i in ids)
            check(z0s == [10.0, 15.0], "swept fiber.z0 read back: %s" % z0s)
            for i in ids:
                r = f["runs"][i]
                t, pos = fh.positions(r)
                check(pos.ndim == 3 and pos.shape[1:] == (8, 3) and pos.shape[0] == t.shape[0],
                      "positions shape %s" % (pos.shape,))
                tz, z = fh.observable(r, "z_mid", fiber=1)
                check(z.shape == tz.shape == t.shape, "z_mid shape %s" % (z.shape,))
                check(fh.parameters(r)["fiber.N"] == 8, "fiber.N read back")
        with fh.open_runs(out) as runs:
            check(len(runs) == 2 and all("fiber.z0" in p for _, p in runs), "open_runs lists runs and parameters")
        check_two_fibers(tmp)
        check_labels()
    return check.summary()


def legend_texts(ax):
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg else []


def check_two_fibers(tmp):
    """Every fiber of a two-fiber run, and no shapes figure without a flip."""
    ini = os.path.join(tmp, "two.ini")
    with open(ini, "w") as f:
        f.write("[fiber]\nN = 8\nz0 = 10\n\n[fiber.2]\nz0 = 35\n\n[run]\nt_end = 200\n")
    two = os.path.join(tmp, "two.h5")
    check(run([FIBFLOW, ini, "-o", two, "--quiet"]) == 0, "the two-fiber run ran")
    if not os.path.exists(two):
        return
    with h5py.File(two, "r") as f:
        z = f["observables/z_mid/value"][()]
        n_flips = [f["fibflow/fibers/%d/flips" % k].shape[0] for k in (1, 2)]
    check(z.shape[1] == 2 and n_flips == [0, 0], "two fibers, no flip in the file (%s, %s)" % (z.shape, n_flips))
    runs = figures.load_runs([two])
    labels = figures.labels_for(runs)
    cap = figures.caption_for(runs)
    for name, fig in (("z_mid", figures.series_figure(runs, labels, "z_mid", r"$z_\mathrm{mid}$ ($d$)", cap)),
                      ("dzdx", figures.dzdx_figure(runs, labels, cap))):
        ax = fig.axes[0]
        lines = ax.get_lines()
        check(len(lines) == 2, "%s: one curve per fiber (%d)" % (name, len(lines)))
        got = legend_texts(ax)
        check(len(got) == 2 and got[0].startswith("fiber 1") and got[1].startswith("fiber 2"),
              "%s: legend names fiber 1 and fiber 2: %s" % (name, got))
        check(len(lines) == 2 and lines[0].get_linestyle() != lines[1].get_linestyle(),
              "%s: the fibers have distinct line styles" % name)
        check(ax.get_title() == "", "%s: no title (%r)" % (name, ax.get_title()))
        check("$" in ax.get_xlabel() and "($d" in ax.get_xlabel() and "$" in ax.get_ylabel(),
              "%s: mathtext axis labels with units: %r, %r" % (name, ax.get_xlabel(), ax.get_ylabel()))
        if name == "z_mid" and len(lines) == 2:
            check(np.array_equal(lines[0].get_ydata(), z[:, 0]) and np.array_equal(lines[1].get_ydata(), z[:, 1]),
                  "z_mid: the curves are the file's two columns")
            check(lines[0].get_xdata()[-1] == 200, "z_mid: t runs to t_end = 200")
        texts = [t.get_text() for t in fig.texts]
        check(any("rung rpy-wall2" in t and "35 d" in t for t in texts),
              "%s: a caption with the rung and fiber 2's z0: %s" % (name, texts))
        figures.plt.close(fig)
    check(figures.shapes_figure(runs[0][1]) is None, "shapes_figure: none without a flip")
    for f, _, _ in runs:
        f.close()
    figdir = os.path.join(tmp, "fig2")
    p = subprocess.run([sys.executable, os.path.join(ROOT, "scripts", "figures.py"), two, "-o", figdir,
                        "--name", "two_", "--shapes"], capture_output=True, text=True, timeout=300)
    check(p.returncode == 0, "figures.py --shapes on a run without a flip exits 0: %s" % p.stderr)
    check(not os.path.exists(os.path.join(figdir, "two_shapes.png")), "no shapes figure without a flip")
    msg = [ln for ln in p.stdout.split("\n") if "no fiber flipped" in ln]
    check(len(msg) == 1, "one line says why the shapes figure is skipped: %r" % p.stdout)
    check(os.path.exists(os.path.join(figdir, "two_z_mid.png")), "the other figures are made")


def check_labels():
    """Legends name the physical parameters that differ; expectations by hand."""
    zipped = [(None, None, {"fiber.A": a, "fiber.k": k, "fiber.N": 20, "output.file": "%s.h5" % a})
              for a, k in ((0.5, 10.0), (1.0, 20.0))]
    got = figures.labels_for(zipped, "fiber.A")
    check(got == ["$A$ = 0.5, $k$ = 10", "$A$ = 1, $k$ = 20"], "a zipped (A, k) sweep labels both: %s" % got)
    pos = [(None, None, {"fiber.z0": z, "fiber.N": 20}) for z in (10.0, 15.0)]
    got = figures.labels_for(pos)
    check(got == ["$z_0$ = 10 d", "$z_0$ = 15 d"], "positions with their unit: %s" % got)
    got = figures.labels_for([(None, None, {"fiber.2.z0": 30.0}), (None, None, {"fiber.2.z0": 35.0})])
    check(got == ["$z_0$ (fiber 2) = 30 d", "$z_0$ (fiber 2) = 35 d"], "a [fiber.2] key: %s" % got)


if __name__ == "__main__":
    sys.exit(main())
