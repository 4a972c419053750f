"""Put the AMPL-protocol stand-in (:mod:`.ipopt_shim`) on PATH as an ``ipopt`` executable.

No real ``ipopt`` executable exists on these machines; with this one, Pyomo's
``SolverFactory('ipopt')`` finds an executable and the ``rebuild`` path takes
the route a user with `idaes get-extensions` or conda would take.
"""

from __future__ import annotations

import os
import stat
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from pyomo.common import Executable

from .ipopt_shim import VERSION

SHIM = Path(__file__).resolve().parent / "ipopt_shim.py"


@contextmanager
def ipopt_on_path(directory: Path) -> Iterator[Path]:
    """Within the block, ``ipopt`` on PATH (written into ``directory``) runs the shim."""
    exe = Path(directory) / "ipopt"
    # `-v` answered by the shell: Pyomo gives `ipopt -v` 2 s, which a Python start can
    # exceed on a loaded machine (seen with both cores busy)
    exe.write_text(f'#!/bin/sh\n'
                   f'if [ "$1" = "-v" ] && [ $# -eq 1 ]; then echo "{VERSION}"; exit 0; fi\n'
                   f'exec "{sys.executable}" "{SHIM}" "$@"\n')
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    old = os.environ.get("PATH", "")
    os.environ["PATH"] = f"{exe.parent}{os.pathsep}{old}"
    Executable("ipopt").rehash()
    try:
        yield exe
    finally:
        os.environ["PATH"] = old
        Executable("ipopt").rehash()
