"""Checks of C9 and C10 on a run's ``log.csv`` that can fail (docs/claims.md).

* :func:`clip_report` (C10): recomputes every squared speed reference *before*
  the final clip of ``allocation.speeds_from_sq`` from the logged thrust and
  torque references (21) / (23)-(24) and counts the attitude steps at which
  the clip changed one. With the NMPC constraints (20), (25) doing their job
  the count is zero; a step whose pre-clip reference leaves [0, Omega_max^2]
  would be counted, so the check fails if the constraints do not act.
* :func:`yaw_report` (C9): after each reconfiguration, the applied yaw
  torque (from the rotors' actual speeds) equals the prediction (26) that
  the fault NMPC used, recomputed here from the logged references and the
  estimate; and the yaw is not regulated (it drifts far beyond what the
  healthy NMPC allowed).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ...control.allocation import fault_speeds_sq, healthy_speeds_sq, uncontrolled_yaw_torque
from ...physics.params import FaultAllocation, QuadParams

CLIP_TOL = 1e-6
"""A pre-clip squared reference beyond [0, Omega_max^2] by more than this times
Omega_max^2 is counted as "the clip changed it". IPOPT meets (20), (25) to its
tolerance (1e-8 on the scaled problem), so references on an active bound may
sit ~1e-8 Omega_max^2 outside it; those are counted as ``at_bound``, not clipped."""

YAW_TORQUE_TOL = 1e-3
"""Largest |applied - predicted (26)| yaw torque, in units of b Omega_max^2 (D3 scale)."""

ALPHA_MATCH = 1e-3
"""Steps whose estimate is this close to the true stuck value are the ones (26) must match."""

_TAU_R = ["tau_phi_r", "tau_theta_r", "tau_psi_r"]


def pre_clip_speeds_sq(log: pd.DataFrame, params: QuadParams) -> np.ndarray:
    """Squared speed references before the clip, one row per attitude step [rpm^2]."""
    out = np.empty((len(log), 4))
    fas = {i: FaultAllocation.for_rotor(params, i) for i in range(1, 5)}
    for k, r in enumerate(log.itertuples(index=False)):
        tau = np.array([getattr(r, c) for c in _TAU_R])
        rotor = int(r.mode_rotor)
        if rotor == 0:
            out[k] = healthy_speeds_sq(params, r.T_r, tau)  # (21)
        else:
            oa = (r.mode_alpha * params.Omega_max) ** 2
            out[k] = fault_speeds_sq(fas[rotor], r.T_r, tau[:2], oa)  # (23)-(24)
    return out


def clip_report(log: pd.DataFrame, params: QuadParams) -> dict:
    """C10: how often the final clip changed a reference, and how close refs came to the bounds.

    Returns
    -------
    dict
        ``clipped_steps`` (beyond a bound by more than :data:`CLIP_TOL`),
        ``at_bound_steps`` (on a bound: (20)/(25) active), ``steps``, ``max_excess``,
        ``pre_min_sq`` / ``pre_max_sq`` (pre-clip squared speeds over Omega_max^2)
        and ``logged_match`` (the recomputed references, clipped, equal the logged
        ones: the recomputation itself is checked).
    """
    pre = pre_clip_speeds_sq(log, params) / params.Omega_max_sq  # in units of Omega_max^2
    excess = np.maximum(-pre, pre - 1.0)  # > 0: outside [0, 1]
    clipped = np.any(excess > CLIP_TOL, axis=1)
    at_bound = np.any(excess > -CLIP_TOL, axis=1)
    logged = log[[f"Omega{i}_r" for i in range(1, 5)]].to_numpy() ** 2 / params.Omega_max_sq
    # the log's own precision: 4 decimals in rpm
    match = bool(np.allclose(np.clip(pre, 0.0, 1.0), logged, rtol=0.0, atol=1e-6))
    return {"clipped_steps": int(clipped.sum()), "at_bound_steps": int(at_bound.sum()),
            "steps": len(log), "max_excess": float(max(excess.max(), 0.0)),
            "pre_min_sq": float(pre.min()), "pre_max_sq": float(pre.max()),
            "logged_match": match}


def yaw_report(log: pd.DataFrame, params: QuadParams) -> dict:
    """C9: applied yaw torque against (26) after reconfiguration; yaw drift healthy vs fault."""
    fault = log[log["mode_rotor"] > 0]
    healthy = log[log["mode_rotor"] == 0]
    scale = params.b * params.Omega_max_sq
    exact = fault[(fault["mode_rotor"] == fault["stuck_rotor_true"])
                  & ((fault["mode_alpha"] - fault["stuck_alpha_true"]).abs() < ALPHA_MATCH)]
    err, pred_err = [], []
    for r in exact.itertuples(index=False):
        fa = FaultAllocation.for_rotor(params, int(r.mode_rotor))
        oa = (r.mode_alpha * params.Omega_max) ** 2
        pred = uncontrolled_yaw_torque(fa, r.T_r, np.array([r.tau_phi_r, r.tau_theta_r]), oa)
        pred_err.append(abs(pred - r.tau_psi_r) / scale)  # the NMPC used (26)
        err.append(abs(r.tau_psi - pred) / scale)  # the plant got (26)
    return {
        "fault_steps": len(fault), "checked_steps": len(err),
        "max_applied_vs_26": float(max(err)) if err else None,
        "max_logged_vs_26": float(max(pred_err)) if pred_err else None,
        "max_abs_psi_healthy_deg": _max_abs_deg(healthy["psi"]),
        "max_abs_psi_fault_deg": _max_abs_deg(fault["psi"]),
    }


def _max_abs_deg(x: pd.Series) -> float | None:
    return float(np.degrees(x.abs().max())) if len(x) else None
