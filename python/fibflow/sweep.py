"""A sweep file's /summary as a table: one row per run, the swept keys first.

    import fibflow
    with h5py.File("out/example.h5", "r") as f:
        table = fibflow.sweep_summary(f)
    print(table.format())                     # what `python -m fibflow summary` prints
    z0, tau1 = table["fiber.z0"], table["tau1"]   # numpy arrays, units in table.units

/summary holds one dataset per column (doc/model.md section 7): id, the swept
keys, status, n_flips, tau1, tau2 (d/v_m), dz_per_tau (d), migration_rate,
lag_rate (v_m), n_rhs, cpu_s (s); each carries its unit in the attribute
``fibflow_unit`` ("1" dimensionless, "" text).
"""

import h5py
import numpy as np

from .h5 import decode, unit

# Columns shown after the swept keys, in this order; the id goes last because
# it is the widest and the least read.
_RESULT_COLUMNS = ("status", "n_flips", "tau1", "tau2", "dz_per_tau", "migration_rate",
                   "lag_rate", "n_rhs", "cpu_s")


def sweep_keys(f):
    """The swept scene keys of a sweep file, in the order of its [sweep] section
    (zipped keys included), from the /sweep attribute ``keys``."""
    if "sweep" not in f or "keys" not in f["sweep"].attrs:
        return []
    return [k.strip() for k in decode(f["sweep"].attrs["keys"]).split(",") if k.strip()]


def zip_keys(f):
    """The keys of the sweep file's [sweep.zip] (they vary together), or []."""
    if "sweep" not in f or "zip_keys" not in f["sweep"].attrs:
        return []
    return [k.strip() for k in decode(f["sweep"].attrs["zip_keys"]).split(",") if k.strip()]


class SummaryTable:
    """The rows of a sweep's /summary.

    columns: the column names, swept keys first (``swept`` lists them), then
    the results and the run id.  ``table[name]`` is a column as a numpy array
    (text columns as arrays of str); ``units[name]`` its unit (None when the
    file predates unit attributes); ``rows()`` the rows as tuples of Python
    values; ``format()`` the aligned text table.  Times in d/v_m, lengths in d,
    velocities in v_m, as the units say."""

    def __init__(self, columns, data, units, swept):
        self.columns = list(columns)
        self.swept = list(swept)
        self.units = dict(units)
        self._data = dict(data)

    def __len__(self):
        return len(self._data[self.columns[0]]) if self.columns else 0

    def __getitem__(self, name):
        return self._data[name]

    def __contains__(self, name):
        return name in self._data

    def rows(self):
        """The rows, one tuple of Python values per run, in the order of ``columns``."""
        cols = [self._data[c] for c in self.columns]
        return [tuple(decode(c[i]) for c in cols) for i in range(len(self))]

    def format(self, precision=6):
        """The table as aligned text: a header row of names, a row of units in
        brackets ("[1]" dimensionless, blank for text), one row per run;
        columns separated by at least two spaces, numbers to precision digits."""
        def cell(v):
            if isinstance(v, float):
                return "%.*g" % (precision, v)
            return str(v)
        head = list(self.columns)
        units = []
        for c in self.columns:
            u = self.units.get(c)
            units.append("?" if u is None else ("[%s]" % u if u else ""))
        body = [[cell(v) for v in row] for row in self.rows()]
        lines = [head, units] + body
        width = [max(len(r[i]) for r in lines) for i in range(len(head))]
        numeric = [self._data[c].dtype.kind in "iuf" for c in self.columns]

        def line(r):
            return "  ".join(s.rjust(w) if num else s.ljust(w)
                             for s, w, num in zip(r, width, numeric)).rstrip()
        return "\n".join(line(r) for r in lines) + "\n"


def sweep_summary(f):
    """The /summary of a sweep file f (an open h5py.File or its path) as a
    SummaryTable: swept keys first, then the result columns and the id.
    ValueError when f has no /summary (not a sweep file, or a sweep that never
    reached its end: ``fibflow-sweep --resume`` writes it)."""
    if not isinstance(f, h5py.Group):
        with h5py.File(f, "r") as g:
            return sweep_summary(g)
    if "summary" not in f:
        raise ValueError("%s: no /summary (not a fibflow-sweep file, or the sweep did not finish)"
                         % f.file.filename)
    g = f["summary"]
    swept = [k for k in sweep_keys(f) if k in g]
    rest = [c for c in _RESULT_COLUMNS if c in g]
    others = sorted(c for c in g if c not in swept and c not in rest and c != "id")
    columns = swept + rest + others + (["id"] if "id" in g else [])
    data, units = {}, {}
    for c in columns:
        v = g[c][()]
        if v.dtype.kind in "SO":
            v = np.array([decode(x) for x in v], dtype=object)
        data[c] = v
        units[c] = unit(g[c])
    return SummaryTable(columns, data, units, swept)
