"""``python3 -m fibflow``: see fibflow.cli."""

import sys

from .cli import main

sys.exit(main())
