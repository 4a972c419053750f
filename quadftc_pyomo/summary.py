"""The ``summary.json`` of a run: outcome, detections, tracking, NMPC timing."""

from __future__ import annotations

import numpy as np
import pandas as pd

from .fdi import beta_equivalent, threshold
from .params import QuadParams

MS_KEYS = ("mean_ms", "median_ms", "p95_ms", "p99_ms", "max_ms")


def timing_stats(ms: np.ndarray) -> dict:
    """n, mean, median, 95th and 99th percentile and max of times in ms."""
    ms = np.asarray(ms, dtype=float)
    if ms.size == 0:
        return {"n": 0, **{k: None for k in MS_KEYS}}
    return {
        "n": int(ms.size),
        "mean_ms": float(np.mean(ms)),
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "p99_ms": float(np.percentile(ms, 99)),
        "max_ms": float(np.max(ms)),
    }


def _nmpc_block(log: pd.DataFrame) -> dict:
    out = timing_stats(log["nmpc_ms"].to_numpy())
    out["solver_failures"] = int(log["nmpc_fallback"].sum()) if len(log) else 0
    out["mean_iterations"] = float(log["nmpc_iterations"].mean()) if len(log) else None
    for part in ("update", "solve", "load"):
        col = f"nmpc_{part}_ms"
        out[f"{part}_mean_ms"] = float(log[col].mean()) if len(log) else None
    return out


DETECTION_WINDOW_S = 0.02  # paper Sec. 4: detection "within two sampling time periods"


def _match_faults(fault_truth: list[dict], detections: list[dict], t_end: float,
                  fdi_log: pd.DataFrame | None = None,
                  params: QuadParams | None = None) -> list[dict]:
    """Pair each true fault event with the first detection after it.

    With the FDI log, each event also gets the largest ||d|| in the
    0.02 s after it and the beta of (42) at which that would have crossed the
    threshold: ``beta_for_window = max ||d|| / (sqrt(2) Omega_max^2)``.
    """
    out = []
    for k, f in enumerate(fault_truth):
        t_next = fault_truth[k + 1]["t"] if k + 1 < len(fault_truth) else np.inf
        hits = [d for d in detections if f["t"] <= d["t"] < t_next]
        first = hits[0] if hits else None
        row = dict(f)
        row["detected"] = first is not None
        row["delay_s"] = (first["t"] - f["t"]) if first else None
        row["rotor_isolated"] = first["rotor"] if first else None
        # the estimate in force at the end of this fault period
        last = hits[-1] if hits else None
        row["alpha_estimated"] = last["alpha_estimated"] if last else None
        row["alpha_error"] = (
            abs(last["alpha_estimated"] - f["alpha_true"]) if last else None
        )
        if fdi_log is not None and len(fdi_log) and params is not None:
            win = fdi_log[(fdi_log["t"] > f["t"]) & (fdi_log["t"] <= f["t"] + DETECTION_WINDOW_S
                                                     + 1e-9)]
            peak = float(win["norm_d"].max()) if len(win) else None
            row["max_norm_d_in_window"] = peak
            row["beta_for_window"] = (beta_equivalent(params, peak)
                                      if peak is not None else None)
        out.append(row)
    return out


def summarize(sc, outcome, log, fdi_log, modes, fault_truth, solver_info, wall_s,
              params: QuadParams) -> dict:
    """Build the summary dictionary of one run (written as ``summary.json``)."""
    detections = [
        {
            "t": float(e.t_detect),
            "t_applied": float(e.t_applied),
            "rotor": int(e.rotor),
            "alpha_estimated": float(e.alpha_estimated),
            "case": e.case,
        }
        for e in modes.events
    ]
    t_end = float(log["t"].iloc[-1]) if len(log) else 0.0
    first_fault = fault_truth[0]["t"] if fault_truth else np.inf
    before = fdi_log["t"] < first_fault if len(fdi_log) else None
    nominal_peak = (float(fdi_log.loc[before, "norm_d"].max())
                    if before is not None and before.any() else None)
    false_alarms = [d for d in detections if d["t"] < first_fault]

    if len(log):
        err = np.linalg.norm(
            log[["x", "y", "z"]].to_numpy() - log[["x_r", "y_r", "z_r"]].to_numpy(), axis=1
        )
        tracking = {
            "rms_m": float(np.sqrt(np.mean(err**2))),
            "max_m": float(np.max(err)),
            "final_m": float(err[-1]),
        }
        att_err = log[["phi", "theta"]].to_numpy() - log[["phi_r", "theta_r"]].to_numpy()
        attitude = {"rms_roll_pitch_deg": float(np.rad2deg(np.sqrt(np.mean(att_err**2))))}
        faulty = log["mode_rotor"] > 0
        speeds = log[[f"Omega{j}" for j in range(1, 5)]].to_numpy()
        refs = log[[f"Omega{j}_r" for j in range(1, 5)]].to_numpy()
        psi = log["psi"].to_numpy()
        yaw = {
            "psi_final_deg": float(np.rad2deg(psi[-1])),
            "max_abs_psi_healthy_deg": float(np.rad2deg(np.max(np.abs(psi[~faulty]))))
            if (~faulty).any() else None,
            "max_abs_psi_fault_deg": float(np.rad2deg(np.max(np.abs(psi[faulty]))))
            if faulty.any() else None,
            "max_abs_rate_rad_s": float(np.max(np.abs(log["wz"].to_numpy()))),
        }
        rotor = {
            "min_rpm": float(speeds.min()),
            "max_rpm": float(speeds.max()),
            "ref_min_rpm": float(refs.min()),
            "ref_max_rpm": float(refs.max()),
            "refs_within_bounds": bool(refs.min() >= 0.0 and refs.max() <= params.Omega_max),
        }
        nmpc = {"healthy": _nmpc_block(log[~faulty]), "faulty": _nmpc_block(log[faulty])}
    else:
        tracking = {"rms_m": None, "max_m": None, "final_m": None}
        attitude, yaw, rotor = {}, {}, {}
        empty = log.iloc[0:0]
        nmpc = {"healthy": _nmpc_block(empty), "faulty": _nmpc_block(empty)}

    return {
        "scenario": sc.name,
        "outcome": outcome.value,
        "outcome_message": outcome.message,
        "t_end_s": t_end,
        "duration_s": sc.duration,
        "solver_path": sc.controller.solver,
        "omega_max_rpm": params.Omega_max,
        "detections": detections,
        "faults": _match_faults(fault_truth, detections, t_end, fdi_log, params),
        "false_alarms": len(false_alarms),
        "unisolated": int(modes.unisolated),
        "fdi": {
            "beta": sc.fdi.beta,
            "gamma_rpm2": threshold(params, sc.fdi.beta),  # (42)
            "enabled": sc.fdi.enabled,
            "max_norm_d_before_fault": nominal_peak,
            "beta_before_fault": (beta_equivalent(params, nominal_peak)
                                  if nominal_peak is not None else None),
        },
        "tracking": tracking,
        "attitude": attitude,
        "yaw": yaw,
        "rotor_speeds": rotor,
        "nmpc": nmpc,
        "solver": solver_info,
        "wall_s": float(wall_s),
    }
