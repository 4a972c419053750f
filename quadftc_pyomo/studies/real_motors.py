"""Real-motors study: the scheme against a first-order rotor lag tau_m.

The package's plant with rotor dynamics (``Plant(tau_m=...)``) flies the
paper's scenarios (``nominal``, ``alpha_change``) under three controllers:

* ``paper``: the paper's scheme unchanged (instant rotors (7), Table 2);
* ``paper_Np10``: the same with the lag-aware horizon, to separate the horizon
  from the rotor model;
* ``lag``: the lag-aware options (NMPC and FDI, docs/real_motors.md) with the
  controller's assumed tau_m equal to the plant's, 50 % below (``lag_x0.5``)
  and 50 % above (``lag_x1.5``).

Each run reports outcome, false alarms, detection delay, isolation, estimate
error and tracking RMS; the study lists the largest tau_m each survives.
Run: ``make real-motors`` (about two minutes on 2 cores); results in
results/real_motors.{csv,md,png}.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, replace
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import pandas as pd

from ..loop.simulation import ClosedLoop, SimulationResult, raise_if_interrupted
from ..spec.config import Scenario
from ..spec.scenario import load_scenario
from ..stops import exits_on_stop

TAUS_MS = (0, 2, 5, 10, 20, 30, 50, 72, 100)
"""Plant motor time constants of the sweep [ms] (72 ms: a widely used Crazyflie set)."""
TARGET_TAUS_MS = (10, 20, 30, 50, 72)
"""The issue's targets; the mismatched controllers run at these."""
LAG_HORIZON = 10
"""Healthy NMPC horizon N_p of the lag-aware option (docs/real_motors.md: 5 diverges)."""
FLIGHTS = ("nominal", "alpha_change")
ISOLATED_ROTOR = 4  # the paper scenario's stuck rotor
ESTIMATE_TOL = 0.01  # [-] target on |alpha_est - alpha_true|
RMS_TARGET_CM = 5.0


@dataclass(frozen=True)
class Case:
    """One run of the study: flight, plant tau_m [ms], controller scheme."""

    flight: str
    tau_ms: float
    scheme: str  # "paper", "paper_Np10", "lag", "lag_x0.5", "lag_x1.5"

    @property
    def assumed_ms(self) -> float:
        """The controller's assumed tau_m [ms] (0: instant rotors)."""
        if not self.scheme.startswith("lag"):
            return 0.0
        return self.tau_ms * (float(self.scheme[5:]) if "_x" in self.scheme else 1.0)


def cases() -> list[Case]:
    """The grid: every scheme at every tau_m it is meant for, on both flights."""
    out = []
    for flight in FLIGHTS:
        for tau in TAUS_MS:
            out += [Case(flight, tau, "paper"), Case(flight, tau, "paper_Np10")]
            if tau > 0:
                out.append(Case(flight, tau, "lag"))
            if tau in TARGET_TAUS_MS:
                out += [Case(flight, tau, "lag_x0.5"), Case(flight, tau, "lag_x1.5")]
    return out


def scenario_for(sc: Scenario, case: Case) -> Scenario:
    """``sc`` with ``case``'s plant lag (``vehicle.tau_m``) and controller: the scheme's
    horizon, ``controller.rotor_model`` and the assumed ``controller.tau_m``."""
    ctl = sc.controller
    if case.scheme != "paper":
        ctl = replace(ctl, healthy=replace(ctl.healthy, horizon=LAG_HORIZON))
    if case.assumed_ms > 0:
        ctl = replace(ctl, rotor_model="lag", tau_m=case.assumed_ms / 1e3)
    return replace(sc, vehicle=replace(sc.vehicle, tau_m=case.tau_ms / 1e3), controller=ctl)


def metrics(res: SimulationResult) -> dict:
    """Outcome, false alarms, detection, isolation, estimate error, tracking RMS of a run."""
    log = res.log
    err = np.linalg.norm(log[["x", "y", "z"]].to_numpy() - log[["x_r", "y_r", "z_r"]].to_numpy(),
                         axis=1)  # fmt: skip
    faults = res.fault_truth
    t_first = faults[0]["t"] if faults else math.inf
    false = [e for e in res.events if e.t_detect < t_first or e.rotor != ISOLATED_ROTOR]
    out = {"outcome": res.outcome.value, "t_end": float(log["t"].iloc[-1]) if len(log) else 0.0,
           "false_alarms": len(false), "events": len(res.events),
           "rms_cm": 100.0 * float(np.sqrt(np.mean(err**2))) if len(err) else math.nan}  # fmt: skip
    bounds = [f["t"] for f in faults[1:]] + [math.inf] * bool(faults)
    delays, est_err, isolated = [], [], []
    for f, t_next in zip(faults, bounds, strict=True):
        answers = [e for e in res.events if f["t"] <= e.t_detect < t_next]
        if not answers:
            continue
        delays.append(answers[0].t_detect - f["t"])
        isolated.append(all(e.rotor == f["rotor"] for e in answers))
        est_err.append(abs(answers[-1].alpha_estimated - f["alpha_true"]))  # the one flown with
    out["detected"] = f"{len(delays)}/{len(faults)}"
    out["delay_ms"] = 1e3 * max(delays) if delays else math.nan
    out["isolated"] = bool(isolated) and all(isolated) and len(isolated) == len(faults)
    out["est_err"] = max(est_err) if est_err else math.nan
    out["nmpc_ms"] = float(log["nmpc_ms"].median()) if len(log) else math.nan
    return out


def passes(row: dict, faulty: bool) -> bool:
    """The issue's targets for one run."""
    ok = row["outcome"] == "completed" and row["false_alarms"] == 0
    ok = ok and row["rms_cm"] <= RMS_TARGET_CM
    if faulty:
        ok = ok and row["isolated"] and row["est_err"] <= ESTIMATE_TOL
    return bool(ok)


def run_case(case: Case, scenarios: Path = Path("scenarios")) -> dict:
    """Fly one case; its row of results/real_motors.csv."""
    loop = ClosedLoop(scenario_for(load_scenario(scenarios / f"{case.flight}.yaml"), case))
    res = raise_if_interrupted(loop.run())
    row = {"flight": case.flight, "tau_ms": case.tau_ms, "scheme": case.scheme,
           "assumed_ms": case.assumed_ms, **metrics(res)}  # fmt: skip
    row["pass"] = passes(row, bool(res.fault_truth))
    return row


def survives(df: pd.DataFrame) -> pd.DataFrame:
    """Largest tau_m [ms] up to which every run of a scheme on a flight passes."""
    rows = []
    for (flight, scheme), g in df.groupby(["flight", "scheme"], sort=False):
        g = g.sort_values("tau_ms")
        failed = g[~g["pass"]]
        ok = g if failed.empty else g[g["tau_ms"] < failed["tau_ms"].min()]
        rows.append({"flight": flight, "scheme": scheme,
                     "largest_tau_ms": float(ok["tau_ms"].max()) if len(ok) else math.nan})
    return pd.DataFrame(rows)


def study(out: Path, processes: int = 2) -> pd.DataFrame:
    """Run the grid on ``processes`` workers; write the CSV, the Markdown and the figure."""
    with get_context("fork").Pool(processes) as pool:
        rows = pool.map(run_case, cases(), chunksize=1)
    df = pd.DataFrame(rows)
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "real_motors.csv", index=False)
    figure(df, out / "real_motors.png")
    (out / "real_motors.md").write_text(markdown(df, survives(df)))
    return df


SCHEME_NAMES = {"paper": "paper's scheme", "paper_Np10": "paper's, N_p = 10",
                "lag": "lag-aware", "lag_x0.5": "lag-aware, assumed 0.5 tau_m",
                "lag_x1.5": "lag-aware, assumed 1.5 tau_m"}  # fmt: skip


def figure(df: pd.DataFrame, path: Path) -> None:
    """Tracking RMS and false alarms against tau_m, one line per scheme, per flight."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.5), sharex=True)
    for j, flight in enumerate(FLIGHTS):
        for scheme, g in df[df["flight"] == flight].groupby("scheme", sort=False):
            g = g.sort_values("tau_ms")
            style = "o-" if scheme in ("paper", "lag") else ".--"
            done = g["outcome"] == "completed"
            line = axes[0, j].plot(g["tau_ms"], g["rms_cm"].where(done), style,
                                   label=SCHEME_NAMES[scheme])[0]  # fmt: skip
            axes[0, j].plot(g["tau_ms"][~done], np.full((~done).sum(), 300.0), "x",
                            color=line.get_color())  # fmt: skip
            axes[1, j].plot(g["tau_ms"], g["false_alarms"], style, color=line.get_color())
        axes[0, j].axhline(RMS_TARGET_CM, color="grey", lw=0.8, ls=":")
        axes[0, j].set(yscale="log", title=f"{flight}", ylabel="tracking RMS [cm] (x: diverged)")
        axes[1, j].set(xlabel="plant motor time constant tau_m [ms]", ylabel="false alarms")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.3g}"
    return str(v)


def markdown(df: pd.DataFrame, surv: pd.DataFrame) -> str:
    """results/real_motors.md: the survival table, then every run."""
    cols = ["flight", "tau_ms", "scheme", "assumed_ms", "outcome", "t_end", "false_alarms",
            "detected", "delay_ms", "isolated", "est_err", "rms_cm", "nmpc_ms", "pass"]
    lines = ["# Real motors: the scheme against a first-order rotor lag", "",
             "Generated by `make real-motors` (quadftc_pyomo/studies/real_motors.py); method and "
             "reading: docs/real_motors.md. Plant: the package's, rotor lag tau_m, exact "
             "over each 1 ms step. `pass`: completed, no false alarm, RMS <= 5 cm and, on "
             "alpha_change, both events detected, rotor 4 isolated, stuck value within 0.01.",
             "", "![tracking RMS and false alarms against tau_m](real_motors.png)", "",
             "## Largest tau_m each scheme survives (every run up to it passes)", "",
             "| flight | scheme | largest tau_m [ms] |", "|---|---|---|"]  # fmt: skip
    lines += [f"| {r.flight} | {SCHEME_NAMES[r.scheme]} | {_fmt(r.largest_tau_ms)} |"
              for r in surv.itertuples()]  # fmt: skip
    lines += ["", "## Every run", "", "| " + " | ".join(cols) + " |",
              "|" + "---|" * len(cols)]  # fmt: skip
    order = df.sort_values(["flight", "tau_ms", "assumed_ms"], kind="stable")
    lines += ["| " + " | ".join(_fmt(r[c]) for c in cols) + " |" for _, r in order.iterrows()]
    return "\n".join(lines) + "\n"


@exits_on_stop
def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("results"))
    ap.add_argument("--processes", type=int, default=2)
    args = ap.parse_args(argv)
    df = study(args.out, args.processes)
    print(survives(df).to_string(index=False))


if __name__ == "__main__":
    main()
