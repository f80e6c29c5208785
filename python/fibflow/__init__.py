"""fibflow: read the HDF5 output of the fibflow and fibflow-sweep programs.

    import fibflow
    with fibflow.open_run("out/demo.h5") as run:
        t, z = fibflow.observable(run, "z_mid", fiber=1)   # d/v_m, d
    print(fibflow.sweep_summary("out/example.h5").format())

The reader API is fibflow.h5 (runs, observables, flips; fibers are 1-based),
fibflow.sweep (a sweep's /summary as a table with swept values and units) and
fibflow.cli (``python3 -m fibflow summary|describe FILE``).  Importing this
package needs h5py and numpy only and never loads the C library; the binding
of libfibflow.so (scenes, mobility matrices, velocities, runs) is the
submodule fibflow.lib, loaded only when imported.
"""

from .h5 import (NORMAL_ENDS, OBSERVABLES, UNIT_ATTR, attrs, check_fiber, decode,  # noqa: F401
                 fiber_index, fiber_positions, fiber_result, flips, is_complete, is_run,
                 is_sweep, n_fibers, observable, observable_names, observable_unit, open_run,
                 open_runs, parameters, positions, provenance, run_ids, scene_input,
                 scene_text, status, summary, tau, text, unit)
from .sweep import SummaryTable, sweep_keys, sweep_summary, zip_keys  # noqa: F401
from .cli import describe  # noqa: F401

__version__ = "0.1.0"

