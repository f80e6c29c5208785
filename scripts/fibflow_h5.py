#!/usr/bin/env python3
"""Kept so that old commands and imports go on working: the reader is the
package fibflow (python/fibflow; README "Python").  ``import fibflow_h5``
gives the package's reader API, and ``python3 scripts/fibflow_h5.py FILE
[--run ID]`` is ``python3 -m fibflow describe FILE [--run ID]``."""

import os
import sys

# This checkout's package, even when another one is installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
from fibflow import *  # noqa: E402,F401,F403
from fibflow.h5 import *  # noqa: E402,F401,F403
from fibflow.cli import describe  # noqa: E402,F401
from fibflow.h5 import h5py, np  # noqa: E402,F401  (old callers used fibflow_h5.h5py)
from fibflow import cli as _cli  # noqa: E402


def main(argv=None):
    """The old command line: describe every run of FILE (or --run ID)."""
    return _cli.main(["describe"] + list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
