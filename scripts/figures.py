#!/usr/bin/env python3
"""Figures of fibflow runs: one figure per quantity, one curve per run and fiber.

Works on any fibflow file (single run) or fibflow-sweep file (many runs under
/runs/<id>), or several of them at once:

    python3 scripts/figures.py out/sweep.h5 -o out/fig --name position_
    python3 scripts/figures.py a.h5 b.h5 -o out/fig --label fiber.z0
    python3 scripts/figures.py out/typical.h5 -o out/fig --shapes --gif

Figures (each as PNG and PDF; lengths in d, times in d/v_m):
  <name>z_mid     z_mid against t
  <name>lag       the lag x_M(t) - v0_x(z_M(t)) t against t (doc/model.md 6)
  <name>dzdx      dz against dx from the 2nd to the 4th flip
  <name>dx        dx against t
  <name>shapes    (--shapes) shapes of the first fiber that flipped through one
                  flip, beads to scale, each shifted to its centre of mass;
                  skipped, with a line saying so, when no fiber flipped
  <name>run.gif   (--gif) an animation of one run, every fiber

Axis labels are in mathematical notation with units; curves are labelled with
the physical parameters that differ between the runs (with --label KEY that
key first, then any other key that differs, e.g. A and k of a zipped sweep), a
fiber number for a run of several fibers (also a line style), and a caption
under the axes gives the parameters common to all runs and the rung.
Matplotlib runs with the Agg backend; PDFs carry no creation date, so the same
input gives the same files.
"""

import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402

# This checkout's package (python/fibflow), even when another one is installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import fibflow as fh  # noqa: E402

BEAD_RADIUS = 0.5
# Keys that differ between runs without being physics.
NOT_LABELS = {"output.file", "scene_text", "scene_input", "run.threads"}
# Scene keys as a reader of the paper knows them: (symbol, unit shown after the
# value).  Units in f0 (forces) and dimensionless values are left out of
# legends and captions: they would only repeat the README's unit table.
SYMBOLS = {
    "fiber.N": ("$N$", ""), "fiber.A": ("$A$", ""), "fiber.k": ("$k$", ""),
    "fiber.l0": ("$l_0$", "d"), "fiber.x0": ("$x_0$", "d"), "fiber.y0": ("$y_0$", "d"),
    "fiber.z0": ("$z_0$", "d"), "fiber.tilt": ("tilt", "rad"), "fiber.azimuth": ("azimuth", "rad"),
    "channel.h": ("$h$", "d"), "channel.walls": ("walls", ""),
    "channel.repulsion": (r"$\epsilon$", ""), "channel.repulsion_range": (r"$\delta$", "d"),
    "flow.type": ("flow", ""), "flow.vm": ("$v_m$", ""),
    "flow.shear_rate": (r"$\dot\gamma$", "$v_m/d$"), "model.rung": ("rung", ""),
    "run.rtol": ("rtol", ""), "run.atol": ("atol", ""), "run.stepper": ("stepper", ""),
    "run.t_end": (r"$t_\mathrm{end}$", "$d/v_m$"), "run.dt_out": (r"$\Delta t_\mathrm{out}$", "$d/v_m$"),
}
# The fixed parameters a caption names, in this order.
CAPTION_KEYS = ("fiber.N", "fiber.A", "fiber.k", "fiber.l0", "fiber.z0", "channel.h",
                "flow.type", "flow.vm", "flow.shear_rate")
LINESTYLES = ("-", "--", ":", "-.")
T_LABEL = "$t$ ($d/v_m$)"


def load_runs(paths):
    """[(file, run group, parameters)] for every complete run in paths."""
    out = []
    for p in paths:
        f = h5py.File(p, "r")
        for rid in fh.run_ids(f) or [None]:
            run = f if rid is None else f["runs"][rid]
            if not fh.is_complete(run):
                continue
            out.append((f, run, fh.parameters(run)))
    if not out:
        sys.exit("figures.py: no complete runs in %s" % ", ".join(paths))
    return out


def fmt(v):
    """A parameter value as text (%g for reals)."""
    if isinstance(v, float):
        return "%g" % v
    return str(v)


def param_text(key, value):
    """One parameter as a reader writes it: "$z_0$ = 10 d", "$A$ = 0.5",
    "$z_0$ (fiber 2) = 30 d" for a key of [fiber.2]."""
    parts = key.split(".")
    which = ""
    if len(parts) == 3 and parts[0] == "fiber" and parts[1].isdigit():
        key, which = "fiber." + parts[2], " (fiber %s)" % parts[1]
    sym, unit = SYMBOLS.get(key, (key, ""))
    if key == "flow.type":
        return "%s flow" % fmt(value).capitalize()
    return "%s%s = %s%s" % (sym, which, fmt(value), " " + unit if unit else "")


def differing_keys(params):
    """The physical keys whose values differ between the runs, sorted."""
    keys = sorted({k for p in params for k in p})
    return [k for k in keys if k not in NOT_LABELS and not k.startswith("equivalent.")
            and len({repr(p.get(k)) for p in params}) > 1]


def labels_for(runs, key=None):
    """One label per run naming the parameters that differ between the runs
    ("$A$ = 0.5, $k$ = 20"); with key, that key first (and alone when nothing
    differs).  "" for a single run."""
    params = [p for _, _, p in runs]
    if key:
        missing = [i for i, p in enumerate(params) if key not in p]
        if missing:
            sys.exit("figures.py: --label %s: not a parameter of every run" % key)
    differ = differing_keys(params)
    if key:
        differ = [key] + [k for k in differ if k != key]
    if not differ:
        return ["run %d" % (i + 1) for i in range(len(runs))] if len(runs) > 1 else [""]
    return [", ".join(param_text(k, p.get(k)) for k in differ) for p in params]


def caption_for(runs, key=None):
    """The parameters shared by all runs and the rung(s), as one line."""
    params = [p for _, _, p in runs]
    differ = set(differing_keys(params)) | ({key} if key else set())
    p0 = params[0]
    flow = p0.get("flow.type")
    nf = sorted({fh.n_fibers(r) for _, r, _ in runs})
    shown = []
    for k in CAPTION_KEYS:
        if k in differ or k not in p0:
            continue
        if (k == "flow.vm" and flow != "poiseuille") or (k == "flow.shear_rate" and flow != "shear"):
            continue
        # fibers of one run may differ ([fiber.2] z0 = ...): then every fiber's value
        per = [p0.get(k if j == 1 else "fiber.%d.%s" % (j, k[6:]), p0[k])
               for j in range(1, fh.n_fibers(runs[0][1]) + 1)] if k.startswith("fiber.") else [p0[k]]
        if len(nf) == 1 and len({repr(v) for v in per}) > 1:
            unit = SYMBOLS.get(k, (k, ""))[1]
            shown.append("%s = %s (fibers %s)" % (SYMBOLS.get(k, (k, ""))[0],
                         ", ".join(fmt(v) + (" " + unit if unit else "") for v in per),
                         ", ".join(str(j) for j in range(1, len(per) + 1))))
        else:
            shown.append(param_text(k, p0[k]))
    if nf != [1]:
        shown.append("%s fibers" % "/".join(str(n) for n in nf))
    rungs = sorted({str(p.get("model.rung", "?")) for p in params})
    return ", ".join(shown) + "; rung %s" % ", ".join(rungs)


def curve_label(lab, fiber, many_fibers):
    """A curve's legend entry: the run's label, and its fiber when runs have several."""
    if not many_fibers:
        return lab or None
    return "%s, fiber %d" % (lab, fiber) if lab else "fiber %d" % fiber


def add_caption(fig, text):
    """The caption line under the axes (small text), and room for it."""
    fig.text(0.01, 0.01, text, fontsize=7, ha="left", va="bottom", wrap=True)
    fig.tight_layout(rect=(0, 0.05, 1, 1))


def save(fig, outdir, name):
    """Write fig as NAME.png and NAME.pdf into outdir, close it; the PNG's path."""
    for ext in ("png", "pdf"):
        path = os.path.join(outdir, "%s.%s" % (name, ext))
        meta = {"CreationDate": None} if ext == "pdf" else {}
        fig.savefig(path, dpi=110, metadata=meta)
    plt.close(fig)
    return os.path.join(outdir, name + ".png")


def _legend(ax, n_curves):
    if n_curves:
        ax.legend(fontsize=8)


def series_figure(runs, labels, quantity, ylabel, caption=""):
    """The figure of observable quantity against t: one colour per run, one line
    style per fiber (1-based) of a multi-fiber run."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    many = any(fh.n_fibers(r) > 1 for _, r, _ in runs)
    n_lab = 0
    for i, ((_, run, _), lab) in enumerate(zip(runs, labels)):
        for k in range(1, fh.n_fibers(run) + 1):
            t, v = fh.observable(run, quantity, fiber=k)
            cl = curve_label(lab, k, many)
            n_lab += cl is not None
            ax.plot(t, v, lw=1.2, color="C%d" % (i % 10), ls=LINESTYLES[(k - 1) % len(LINESTYLES)],
                    label=cl)
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(ylabel)
    _legend(ax, n_lab)
    add_caption(fig, caption)
    return fig


def dzdx_figure(runs, labels, caption=""):
    """dz against dx of every fiber between its 2nd and 4th flip (the whole run,
    said in the legend, for a fiber with fewer flips)."""
    fig, ax = plt.subplots(figsize=(5.4, 5.6))
    many = any(fh.n_fibers(r) > 1 for _, r, _ in runs)
    n_lab = 0
    for i, ((_, run, _), lab) in enumerate(zip(runs, labels)):
        for k in range(1, fh.n_fibers(run) + 1):
            t, dx = fh.observable(run, "dx", fiber=k)
            _, dz = fh.observable(run, "dz", fiber=k)
            fl = fh.flips(run, k)
            if len(fl) >= 4:
                sel, note = (t >= fl[1]) & (t <= fl[3]), ""
            else:
                sel = np.ones_like(t, dtype=bool)
                note = "whole run, %d flip%s" % (len(fl), "" if len(fl) == 1 else "s")
            cl = curve_label(lab, k, many)
            if note:
                cl = "%s (%s)" % (cl, note) if cl else note
            n_lab += cl is not None
            ax.plot(dx[sel], dz[sel], lw=1.0, color="C%d" % (i % 10),
                    ls=LINESTYLES[(k - 1) % len(LINESTYLES)], label=cl)
    ax.set_xlabel(r"$\delta x$ ($d$)")
    ax.set_ylabel(r"$\delta z$ ($d$)")
    ax.set_aspect("equal", adjustable="datalim")
    _legend(ax, n_lab)
    add_caption(fig, caption + "; end-to-end vector from the 2nd to the 4th flip")
    return fig


def pick_flip(run):
    """(fiber, flip time, tumbling time) to show: the first fiber (1-based) that
    flipped, its 2nd flip if there is one, tau None after a single flip;
    (None, None, None) when no fiber flipped."""
    for k in range(1, fh.n_fibers(run) + 1):
        fl, ta = fh.flips(run, k), fh.tau(run, k)
        if len(fl) == 0:
            continue
        j = 1 if len(fl) >= 2 else 0
        tau = float(ta[min(j, len(ta) - 1)]) if len(ta) else None
        return k, float(fl[j]), tau
    return None, None, None


def beads(ax, xz, **kw):
    """Draw beads of diameter 1 (d) at the (x, z) centres."""
    ax.add_collection(PatchCollection([Circle((x, z), BEAD_RADIUS) for x, z in xz], **kw))


def shapes_figure(run, n_shapes=9, caption=""):
    """Shapes through one flip of the first fiber that flipped: a grid of
    panels, each shape shifted to its own centre of mass (a common frame), beads
    drawn to scale.  None when no fiber of run flipped: a figure "through a
    flip" would then show no flip."""
    fiber, tf, tau = pick_flip(run)
    if fiber is None:
        return None
    t, r = fh.fiber_positions(run, fiber=fiber)
    half = 0.25 * (tau if tau else (t[-1] - t[0]) / 4)
    lo, hi = max(t[0], tf - half), min(t[-1], tf + half)
    idx = np.unique([int(np.argmin(np.abs(t - x))) for x in np.linspace(lo, hi, n_shapes)])
    L = np.ptp(r[0, :, 0]) + 2 * BEAD_RADIUS
    ncol = 3
    nrow = int(np.ceil(len(idx) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(9.0, 2.9 * nrow + 0.5), squeeze=False)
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
        ax.set_title("$t$ = %.0f $d/v_m$, $z_M$ = %.2f $d$" % (t[i], r[i, :, 2].mean()), fontsize=8)
        ax.tick_params(labelsize=7)
        if n % ncol == 0:
            ax.set_ylabel("$z - z_M$ ($d$)", fontsize=8)
        if n // ncol == nrow - 1:
            ax.set_xlabel("$x - x_M$ ($d$)", fontsize=8)
    which = " of fiber %d" % fiber if fh.n_fibers(run) > 1 else ""
    fig.suptitle("Shapes%s through the flip at $t$ = %.0f $d/v_m$%s"
                 % (which, tf, ", $\\tau$ = %.1f $d/v_m$" % tau if tau else ""))
    add_caption(fig, caption)
    return fig


def animation(run, outdir, name, max_frames=120, caption=""):
    """An animated GIF of every fiber of run (colour per fiber), each in the
    frame of its own centre of mass along x; the GIF's path."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    t, r = fh.positions(run)
    idx = fh.fiber_index(run)
    nf = fh.n_fibers(run)
    step = max(1, len(t) // max_frames)
    frames = list(range(0, len(t), step))
    L = max(np.ptp(r[0, idx == k, 0]) for k in range(1, nf + 1)) + 2 * BEAD_RADIUS
    zlo, zhi = r[:, :, 2].min() - 1, r[:, :, 2].max() + 1
    fig, ax = plt.subplots(figsize=(5.0, 3.8))

    def draw(i):
        ax.clear()
        for k in range(1, nf + 1):
            sel = idx == k
            x = r[i, sel, 0] - r[i, sel, 0].mean()
            beads(ax, zip(x, r[i, sel, 2]), facecolor="C%d" % ((k - 1) % 10), edgecolor="k", lw=0.3)
        ax.set_xlim(-0.6 * L, 0.6 * L)
        ax.set_ylim(zlo, zhi)
        ax.set_aspect("equal")
        ax.set_xlabel("$x - x_M(t)$ ($d$)")
        ax.set_ylabel("$z$ ($d$)")
        ax.set_title("$t$ = %.0f $d/v_m$" % t[i], fontsize=9)
        return []

    fig.text(0.01, 0.01, caption, fontsize=6, ha="left", va="bottom")
    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = os.path.join(outdir, name + ".gif")
    anim.save(path, writer=PillowWriter(fps=15))
    plt.close(fig)
    return path


def main(argv=None):
    """The command line (see the module docstring); returns the exit status."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 epilog="Any fibflow or fibflow-sweep file; see the module docstring.")
    ap.add_argument("files", nargs="+", help="fibflow (.h5) or fibflow-sweep files")
    ap.add_argument("-o", "--outdir", required=True, help="directory for the figures")
    ap.add_argument("--name", default="", help="prefix of the figure names (e.g. position_)")
    ap.add_argument("--label", help="label curves with this parameter first (default: those that differ)")
    ap.add_argument("--shapes", action="store_true",
                    help="also the shapes-through-a-flip figure of the first run (when a fiber flipped)")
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
    cap = caption_for(runs, args.label)
    out, n = args.outdir, args.name
    made = [
        save(series_figure(runs, labels, "z_mid", r"$z_\mathrm{mid}$ ($d$)", cap), out, n + "z_mid"),
        save(series_figure(runs, labels, "lag", r"lag $x_M - v_{0,x}(z_M)\,t$ ($d$)", cap), out, n + "lag"),
        save(dzdx_figure(runs, labels, cap), out, n + "dzdx"),
    ]
    if args.dx:
        made.append(save(series_figure(runs, labels, "dx", r"$\delta x$ ($d$)", cap), out, n + "dx"))
    if args.shapes:
        run0 = runs[0][1]
        fig = shapes_figure(run0, caption=caption_for(runs[:1]))
        if fig is None:
            print("figures.py: %s: no fiber flipped, so no shapes-through-a-flip figure"
                  % (run0.file.filename + ("" if run0.name == "/" else ":" + run0.name)))
        else:
            made.append(save(fig, out, n + "shapes"))
    if args.gif:
        made.append(animation(runs[0][1], out, n + "run", caption=caption_for(runs[:1])))
    for f, _, _ in runs:
        if f.id.valid:
            f.close()
    print("figures.py: %d runs -> %s" % (len(runs), ", ".join(made)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
