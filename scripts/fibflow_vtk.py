#!/usr/bin/env python3
"""Write a fibflow trajectory as a VTK file series that ParaView opens.

    python3 scripts/fibflow_vtk.py out/demo.h5            # -> out/demo.vtu.series
    python3 scripts/fibflow_vtk.py SWEEP.h5 --run 3       # one run of a sweep file

For each frame k of ``/particles/fiber/position`` it writes one VTK XML
unstructured grid ``PREFIX.vtu.d/NAME_<k>.vtu`` (NAME = the last part of PREFIX):
the beads as points (d), the point fields ``fiber`` (1-based fiber number, the
file's ``fiber_index``) and ``bead`` (1-based bead number along its fiber), one
2-point line cell per bond (beads i and i+1 of the same fiber) carrying the
cell field ``fiber``, and the frame's time (d/v_m) as the field ``TimeValue``.
``PREFIX.vtu.series`` (ParaView's JSON file-series format) lists the files with
their times; opening it in ParaView gives one time step per frame.  The HDF5
file is only read.  PREFIX defaults to the input path without ``.h5``, plus
``.run-ID`` for a run of a sweep file; without ``--run`` every complete run of a
sweep file is written.

Why a VTK series and not an XDMF sidecar pointing into the HDF5 file (which
would copy nothing): the XDMF way to address frame k of position/value
[F, B, 3] is a HyperSlab DataItem, and meshio (the independent reader the tests
use, tests/test_vtk.py) reads neither HyperSlab items nor per-frame geometry
in a temporal collection, so such a file could not be checked frame by frame.
The series costs a copy of the positions, written in base64 binary (exact
float64 values).  Bonds are 2-point lines rather than one polyline per fiber
because meshio does not read VTK polyline cells; ParaView draws both alike
(Tube or "Render Lines As Tubes").

Formats: "VTK File Formats" (VTK documentation, XML File Formats): with
header_type="UInt64", an inline binary DataArray is the base64 encoding of the
array's byte count as UInt64 followed by its raw little-endian values; a
field array named TimeValue is VTK's per-file time.  The .series file is the
JSON "file series" meta file of the ParaView Reference Manual (Handling
temporal file series), paths relative to it.  Needs h5py and numpy only.
"""

import argparse
import base64
import json
import os
import shutil
import sys
import tempfile

import h5py
import numpy as np

# This checkout's package (python/fibflow), even when another one is installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import fibflow as fh  # noqa: E402

VTK_LINE = 3  # VTK cell type of a 2-point line segment


def bonds(fiber_index):
    """Bond list, int64 [S, 2]: (i, i + 1) for each pair of consecutive beads of
    one fiber (0-based bead indices into the file's B beads).  fiber_index: [B],
    the file's 1-based fiber number per bead; beads of a fiber are consecutive.
    S = B - number of fibers."""
    f = np.asarray(fiber_index)
    i = np.nonzero(f[:-1] == f[1:])[0].astype(np.int64)
    return np.stack([i, i + 1], axis=1)


def bead_numbers(fiber_index):
    """1-based bead number of each bead along its own fiber, int32 [B]."""
    f = np.asarray(fiber_index)
    out = np.ones(f.shape, dtype=np.int32)
    for j in range(1, f.size):
        if f[j] == f[j - 1]:
            out[j] = out[j - 1] + 1
    return out


def _b64(a, dtype):
    """Inline binary VTK XML data: base64 of (UInt64 byte count, raw values)."""
    raw = np.ascontiguousarray(a, dtype=dtype).tobytes()
    return base64.b64encode(np.uint64(len(raw)).astype("<u8").tobytes() + raw).decode("ascii")


def _array(name, vtk_type, dtype, a, components=1):
    comp = ' NumberOfComponents="%d"' % components if components > 1 else ""
    nm = ' Name="%s"' % name if name else ""
    return ('<DataArray type="%s"%s%s format="binary">%s</DataArray>\n'
            % (vtk_type, nm, comp, _b64(a, dtype)))


def vtu_text(points, fiber, bead, bond, time):
    """One frame as the text of a VTK XML UnstructuredGrid file.
    points: [B, 3] float64 (d); fiber, bead: [B] ints; bond: [S, 2] ints
    (from bonds()); time: float (d/v_m)."""
    points = np.asarray(points, dtype=np.float64)
    bond = np.asarray(bond, dtype=np.int64).reshape(-1, 2)
    nb, ns = points.shape[0], bond.shape[0]
    cell_fiber = np.asarray(fiber)[bond[:, 0]] if ns else np.zeros(0, np.int32)
    return "".join((
        '<?xml version="1.0"?>\n',
        '<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" '
        'header_type="UInt64">\n<UnstructuredGrid>\n',
        '<FieldData>\n',
        '<DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="binary">%s'
        '</DataArray>\n' % _b64([time], "<f8"),
        '</FieldData>\n',
        '<Piece NumberOfPoints="%d" NumberOfCells="%d">\n' % (nb, ns),
        '<PointData Scalars="fiber">\n',
        _array("fiber", "Int32", "<i4", fiber),
        _array("bead", "Int32", "<i4", bead),
        '</PointData>\n<CellData Scalars="fiber">\n',
        _array("fiber", "Int32", "<i4", cell_fiber),
        '</CellData>\n<Points>\n',
        _array("position", "Float64", "<f8", points, 3),
        '</Points>\n<Cells>\n',
        _array("connectivity", "Int64", "<i8", bond.ravel()),
        _array("offsets", "Int64", "<i8", 2 * np.arange(1, ns + 1)),
        _array("types", "UInt8", "u1", np.full(ns, VTK_LINE)),
        '</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n'))


def series_paths(prefix):
    """(the .series file, the directory of the frame files) for PREFIX."""
    return prefix + ".vtu.series", prefix + ".vtu.d"


def _clear(series, frames):
    """Remove a previous series written here: its .series file and a frame
    directory holding nothing but .vtu files.  Raises OSError otherwise."""
    if os.path.isdir(frames) and not os.path.islink(frames):
        names = os.listdir(frames)
        if any(not n.endswith(".vtu") for n in names):
            raise OSError("%s holds files other than .vtu frames; not replaced" % frames)
        for n in names:
            os.remove(os.path.join(frames, n))
        os.rmdir(frames)
    elif os.path.lexists(frames):
        raise OSError("%s exists and is not a directory; not replaced" % frames)
    if os.path.lexists(series):
        os.remove(series)


def write_series(run, prefix, every=1, force=False):
    """Write the series of one run (an h5py Group, see fibflow.open_run).
    every: keep frames 0, every, 2*every, ... and the last one.  An existing
    series at PREFIX is replaced only with force.  The frames are written to a
    temporary directory beside PREFIX and renamed into place, the .series file
    last.  Returns (series path, number of frames written)."""
    series, frames = series_paths(prefix)
    if not force and (os.path.lexists(series) or os.path.lexists(frames)):
        raise FileExistsError("%s exists; --force replaces it" %
                              (series if os.path.lexists(series) else frames))
    pos = run["particles/fiber/position"]
    value, times = pos["value"], pos["time"][()]
    fiber = fh.fiber_index(run).astype(np.int32)
    bead, bond = bead_numbers(fiber), bonds(fiber)
    nf = value.shape[0]
    keep = list(range(0, nf, max(1, int(every))))
    if nf and keep[-1] != nf - 1:
        keep.append(nf - 1)
    name = os.path.basename(prefix)
    width = max(6, len(str(max(nf - 1, 0))))
    parent = os.path.dirname(os.path.abspath(prefix))
    tmp = tempfile.mkdtemp(prefix=".%s.vtu." % name, dir=parent)
    entries = []
    try:
        for k in keep:
            fn = "%s_%0*d.vtu" % (name, width, k)
            with open(os.path.join(tmp, fn), "w") as out:
                out.write(vtu_text(value[k], fiber, bead, bond, float(times[k])))
            entries.append({"name": os.path.basename(frames) + "/" + fn,
                            "time": float(times[k])})
        if force:
            _clear(series, frames)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o777 & ~mask)  # mkdtemp's 0700 -> what a plain mkdir gives
        os.rename(tmp, frames)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    part = series + ".part"
    with open(part, "w") as out:
        json.dump({"file-series-version": "1.0", "files": entries}, out, indent=1)
        out.write("\n")
    os.replace(part, series)
    return series, len(entries)


def default_prefix(path, run_id=None):
    base = path[:-3] if path.endswith(".h5") else path
    return base if run_id is None else "%s.run-%s" % (base, run_id)


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Write a fibflow run as a VTK file series (PREFIX.vtu.series) for ParaView.")
    ap.add_argument("file", help="fibflow HDF5 output (single run or sweep file)")
    ap.add_argument("--run", help="run id of a sweep file (default: every complete run)")
    ap.add_argument("-o", "--output", metavar="PREFIX",
                    help="output prefix (default: FILE without .h5, plus .run-ID for a sweep run)")
    ap.add_argument("--every", type=int, default=1, metavar="K",
                    help="keep every K-th frame and the last one (default 1: all)")
    ap.add_argument("--force", action="store_true", help="replace an existing series")
    a = ap.parse_args(argv)
    if a.every < 1:
        print("fibflow_vtk: --every must be >= 1", file=sys.stderr)
        return 2
    try:
        with h5py.File(a.file, "r") as f:
            if a.run is not None or not fh.is_run(f):
                ids = [a.run] if a.run is not None else [
                    i for i in fh.run_ids(f)
                    if int(fh.decode(f["runs"][i].attrs.get("complete", 0)) or 0)]
                if not ids:
                    print("%s: no complete fibflow run found" % a.file, file=sys.stderr)
                    return 1
                if a.output is not None and len(ids) > 1:
                    print("%s: -o names one series; give --run too" % a.file, file=sys.stderr)
                    return 2
                todo = [(fh.open_run(f, i), a.output or default_prefix(a.file, i)) for i in ids]
            else:
                todo = [(f, a.output or default_prefix(a.file))]
            for run, prefix in todo:
                series, n = write_series(run, prefix, a.every, a.force)
                print("%s: %d frames, %d beads" %
                      (series, n, run["particles/fiber/fiber_index"].shape[0]))
    except FileExistsError as e:
        print("fibflow_vtk: %s" % e, file=sys.stderr)
        return 2
    except (OSError, KeyError, ValueError) as e:
        print("%s: %s" % (a.file, e), file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
