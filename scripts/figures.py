#!/usr/bin/env python3
"""Figures of fibflow runs: one figure per quantity, one curve per run.

Works on any fibflow file (single run) or fibflow-sweep file (many runs under
/runs/<id>), or several of them at once:

    python3 scripts/figures.py out/sweep.h5 -o out/fig --name position_
    python3 scripts/figures.py a.h5 b.h5 -o out/fig --label fiber.z0
    python3 scripts/figures.py out/typical.h5 -o out/fig --shapes --gif

Figures (each as PNG and PDF, axis units d and d/v_m):
  <name>z_mid     z_mid(t)
  <name>lag       lag x_M(t) - v0_x(z_M(t)) t (doc/model.md 6)
  <name>dzdx      dz against dx from the 2nd to the 4th flip
  <name>dx        dx(t)
  <name>shapes    (--shapes) fiber shapes through one flip, beads to scale, in a
                  frame moving with the fiber's centre; tumbling time in the title
  <name>run.gif   (--gif) an animation of one run

Curves are labelled with the parameters that differ between the runs (or with
--label KEY).  Matplotlib runs with the Agg backend; PDFs carry no creation
date, so the same input gives the same files.
"""

import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fibflow_h5 as fh  # noqa: E402

BEAD_RADIUS = 0.5
# Keys that differ between runs without being physics.
NOT_LABELS = {"output.file", "scene_text", "scene_input"}


def load_runs(paths):
    """[(file, run group, label-less parameters)] for every complete run in paths."""
    out = []
    for p in paths:
        f = fh.h5py.File(p, "r")
        for rid in fh.run_ids(f) or [None]:
            run = f if rid is None else f["runs"][rid]
            if rid is not None and not int(fh.attrs(run).get("complete", 0)):
                continue
            out.append((f, run, fh.parameters(run)))
    if not out:
        sys.exit("figures.py: no complete runs in %s" % ", ".join(paths))
    return out


def labels_for(runs, key=None):
    """One label per run: KEY = value, or the keys whose values differ."""
    params = [p for _, _, p in runs]
    if key:
        missing = [i for i, p in enumerate(params) if key not in p]
        if missing:
            sys.exit("figures.py: --label %s: not a parameter of every run" % key)
        return ["%s = %s" % (key, fmt(p[key])) for p in params]
    keys = sorted({k for p in params for k in p})
    differ = [k for k in keys if k not in NOT_LABELS and not k.startswith("equivalent.")
              and len({repr(p.get(k)) for p in params}) > 1]
    if not differ:
        return ["run %d" % (i + 1) for i in range(len(runs))] if len(runs) > 1 else [""]
    return [", ".join("%s = %s" % (k, fmt(p.get(k))) for k in differ) for p in params]


def fmt(v):
    if isinstance(v, float):
        return "%g" % v
    return str(v)


def save(fig, outdir, name):
    for ext in ("png", "pdf"):
        path = os.path.join(outdir, "%s.%s" % (name, ext))
        meta = {"CreationDate": None} if ext == "pdf" else {}
        fig.savefig(path, dpi=110, metadata=meta)
    plt.close(fig)
    return os.path.join(outdir, name + ".png")


def series_figure(runs, labels, quantity, ylabel, outdir, name, title):
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for (_, run, _), lab in zip(runs, labels):
        t, v = fh.observable(run, quantity, fiber=1)
        ax.plot(t, v, lw=1.2, label=lab or None)
    ax.set_xlabel("t (d/v_m)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if any(labels):
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, outdir, name)


def dzdx_figure(runs, labels, outdir, name):
    """dz against dx between the 2nd and 4th flip (all of the run when it has fewer)."""
    fig, ax = plt.subplots(figsize=(5.2, 5.2))
    for (_, run, _), lab in zip(runs, labels):
        t, dx = fh.observable(run, "dx", fiber=1)
        _, dz = fh.observable(run, "dz", fiber=1)
        fl = fh.flips(run)
        sel = (t >= fl[1]) & (t <= fl[3]) if len(fl) >= 4 else np.ones_like(t, dtype=bool)
        note = "" if len(fl) >= 4 else " (all: < 4 flips)"
        ax.plot(dx[sel], dz[sel], lw=1.0, label=(lab + note) if (lab or note) else None)
    ax.set_xlabel("δx (d)")
    ax.set_ylabel("δz (d)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("end-to-end vector, 2nd to 4th flip")
    if any(labels):
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, outdir, name)


def pick_flip(run):
    """(flip time, tumbling time) to show: the 2nd flip if there is one."""
    fl, ta = fh.flips(run), fh.tau(run)
    if len(fl) == 0:
        return None, None
    k = 1 if len(fl) >= 2 else 0
    tau = ta[min(k, len(ta) - 1)] if len(ta) else None
    return fl[k], tau


def beads(ax, xz, **kw):
    ax.add_collection(PatchCollection([Circle((x, z), BEAD_RADIUS) for x, z in xz], **kw))


def shapes_figure(run, outdir, name, n_shapes=9):
    """Shapes through one flip: a grid of panels, each shape shifted to its own
    centre of mass (a common frame), beads drawn to scale."""
    t, r = fh.fiber_positions(run, fiber=1)
    tf, tau = pick_flip(run)
    if tf is None:
        lo, hi = t[0], t[-1]
    else:
        half = 0.25 * (tau if tau else (t[-1] - t[0]) / 4)
        lo, hi = max(t[0], tf - half), min(t[-1], tf + half)
    idx = np.unique([int(np.argmin(np.abs(t - x))) for x in np.linspace(lo, hi, n_shapes)])
    L = np.ptp(r[0, :, 0]) + 2 * BEAD_RADIUS
    ncol = 3
    nrow = int(np.ceil(len(idx) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(9.0, 2.9 * nrow), squeeze=False)
    cmap = plt.get_cmap("viridis")
    for n, ax in enumerate(axes.flat):
        if n >= len(idx):
            ax.axis("off")
            continue
        i = idx[n]
        x = r[i, :, 0] - r[i, :, 0].mean()
        z = r[i, :, 2] - r[i, :, 2].mean()
        beads(ax, zip(x, z), facecolor=cmap(n / max(1, len(idx) - 1)), edgecolor="k", lw=0.3)
        ax.set_xlim(-0.6 * L, 0.6 * L)
        ax.set_ylim(-0.6 * L, 0.6 * L)
        ax.set_aspect("equal")
        ax.set_title("t = %.0f, z_M = %.2f" % (t[i], r[i, :, 2].mean()), fontsize=8)
        ax.tick_params(labelsize=7)
        if n % ncol == 0:
            ax.set_ylabel("z − z_M (d)", fontsize=8)
        if n // ncol == nrow - 1:
            ax.set_xlabel("x − x_M (d)", fontsize=8)
    fig.suptitle("fiber shapes through a flip" + (", τ = %.1f d/v_m" % tau if tau else ""))
    fig.tight_layout()
    return save(fig, outdir, name)


def animation(run, outdir, name, max_frames=120):
    from matplotlib.animation import FuncAnimation, PillowWriter

    t, r = fh.fiber_positions(run, fiber=1)
    step = max(1, len(t) // max_frames)
    frames = list(range(0, len(t), step))
    L = np.ptp(r[0, :, 0]) + 2 * BEAD_RADIUS
    zlo, zhi = r[:, :, 2].min() - 1, r[:, :, 2].max() + 1
    fig, ax = plt.subplots(figsize=(5.0, 3.6))

    def draw(i):
        ax.clear()
        x = r[i, :, 0] - r[i, :, 0].mean()
        beads(ax, zip(x, r[i, :, 2]), facecolor="tab:blue", edgecolor="k", lw=0.3)
        ax.set_xlim(-0.6 * L, 0.6 * L)
        ax.set_ylim(zlo, zhi)
        ax.set_aspect("equal")
        ax.set_xlabel("x − x_M(t) (d)")
        ax.set_ylabel("z (d)")
        ax.set_title("t = %.0f d/v_m" % t[i])
        return []

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = os.path.join(outdir, name + ".gif")
    anim.save(path, writer=PillowWriter(fps=15))
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                 epilog="Any fibflow or fibflow-sweep file; see the module docstring.")
    ap.add_argument("files", nargs="+", help="fibflow (.h5) or fibflow-sweep files")
    ap.add_argument("-o", "--outdir", required=True, help="directory for the figures")
    ap.add_argument("--name", default="", help="prefix of the figure names (e.g. position_)")
    ap.add_argument("--label", help="label curves with this parameter (default: those that differ)")
    ap.add_argument("--shapes", action="store_true", help="also the shapes-through-a-flip figure of the first run")
    ap.add_argument("--gif", action="store_true", help="also an animated GIF of the first run")
    ap.add_argument("--dx", action="store_true", help="also dx(t) (the length series figure)")
    args = ap.parse_args(argv)
    for p in args.files:
        if not os.path.exists(p):
            ap.error("%s: no such file" % p)
    os.makedirs(args.outdir, exist_ok=True)
    runs = load_runs(args.files)
    if args.label:
        # curves in the order of the labelled value (sweep files hold runs in dispatch order)
        runs.sort(key=lambda r: (str(type(r[2].get(args.label))), r[2].get(args.label)))
    labels = labels_for(runs, args.label)
    n = args.name
    made = [
        series_figure(runs, labels, "z_mid", "z_mid (d)", args.outdir, n + "z_mid", "z_mid(t)"),
        series_figure(runs, labels, "lag", "x_M − v0_x(z_M) t (d)", args.outdir, n + "lag", "lag"),
        dzdx_figure(runs, labels, args.outdir, n + "dzdx"),
    ]
    if args.dx:
        made.append(series_figure(runs, labels, "dx", "δx (d)", args.outdir, n + "dx", "δx(t)"))
    if args.shapes:
        made.append(shapes_figure(runs[0][1], args.outdir, n + "shapes"))
    if args.gif:
        made.append(animation(runs[0][1], args.outdir, n + "run"))
    for f, _, _ in runs:
        if f.id.valid:
            f.close()
    print("figures.py: %d runs -> %s" % (len(runs), ", ".join(made)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
