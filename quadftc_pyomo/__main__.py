"""``python -m quadftc_pyomo``: see :mod:`quadftc_pyomo.cli`."""

import sys

from .cli import main

sys.exit(main())
