"""Where the ``persistent`` path spends its time (section of ``timings.md``).

Three views of the same replay of the problem sequences:

* the path's own split (:class:`~quadftc_pyomo.nmpc.solvers.SolveTiming`):
  update (parameters, shifted warm start), solve (the ``nlpsol`` call), load
  (solution read back and feasibility check);
* IPOPT's fixed cost per call, measured on the direct-CasADi NLP by solving
  again from its own optimum (0 iterations), and the cost per iteration;
* ``cProfile``: the Python functions with the largest own time.
"""

from __future__ import annotations

import cProfile
import io
import pstats
import time

import numpy as np

from ..config import IpoptSettings
from ..params import QuadParams
from .direct_casadi import DirectNMPC
from .paths import PackagePath
from .sequence import contiguous

PROFILE_STEPS = 150
"""Problems per NMPC replayed for the profile (the sequence is cut there)."""


def _replay(solver, seq) -> list:
    out, prev = [], None
    for pr in seq:
        if not contiguous(prev, pr):
            solver.reset()
        out.append(solver.solve(pr))
        prev = pr
    return out


def fixed_cost_ms(d: DirectNMPC, seq, repeats: int = 30) -> float:
    """Median time of an IPOPT call that starts at its own optimum [ms]."""
    d.reset()
    d.solve(seq[0])
    _, _, run = d._fns[1]  # the warm solver, bound to the path's arrays
    ts = []
    for _ in range(repeats):
        d._x0[:], d._lam_x0[:], d._lam_g0[:] = d._x, d._lam_x, d._lam_g
        t0 = time.perf_counter()
        run()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def profile_persistent(seqs: dict, settings: dict, params: QuadParams, ipopt: IpoptSettings,
                       quick: bool = False) -> str:  # fmt: skip
    """Markdown text of the profile of the persistent path on ``seqs``."""
    lines = ["| NMPC | steps | update | solve (nlpsol call) | load | total | mean iter | "
             "IPOPT fixed cost (0 iter) | per iteration |",
             "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    prof_text = ""
    for kind, seq in seqs.items():
        seq = seq[: 10 if quick else PROFILE_STEPS]
        if not seq:
            continue
        rotor = seq[0].rotor or 4
        pp = PackagePath("persistent", params, settings[kind], ipopt, kind, rotor)
        _replay(pp, seq)  # touch every code path once
        if kind == "healthy":
            prof = cProfile.Profile()
            prof.enable()
            outs = _replay(pp, seq)
            prof.disable()
            buf = io.StringIO()
            pstats.Stats(prof, stream=buf).sort_stats("tottime").print_stats(8)
            prof_text = buf.getvalue()
        outs = _replay(pp, seq)  # timed without the profiler
        up = np.mean([o.update_ms for o in outs])
        so = np.mean([o.solve_ms for o in outs])
        lo = np.mean([o.load_ms for o in outs])
        tot = np.mean([o.total_ms for o in outs])
        it = np.mean([o.iterations for o in outs])
        d = DirectNMPC(params, settings[kind], ipopt, kind, rotor)
        fixed = fixed_cost_ms(d, seq)
        per_it = (so - fixed) / it if it > 0 else float("nan")
        lines.append(f"| {kind} | {len(seq)} | {up:.3f} | {so:.3f} | {lo:.3f} | {tot:.3f} | "
                     f"{it:.2f} | {fixed:.3f} | {per_it:.3f} |")
    lines += ["", "Times in ms, mean per step. 'per iteration' = (solve - fixed cost) / "
              "iterations. cProfile of the healthy replay, own time per function (the IPOPT "
              "call through `Function.buffer()` is C code and counts in the caller's own "
              "time):", ""]  # fmt: skip
    body = [ln for ln in prof_text.splitlines() if ln.strip()]
    start = next((i for i, ln in enumerate(body) if ln.lstrip().startswith("ncalls")), 0)
    lines += ["```"] + [ln.replace("/work/main/", "") for ln in body[start : start + 9]] + ["```"]
    return "\n".join(lines)
