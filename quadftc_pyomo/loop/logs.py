"""Columns and rows of a run's ``log.csv`` and ``fdi.csv``, built by column name."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..control.fdi import FDIOutput
from ..control.ftc import AttitudeRecord
from ..control.trajectory import RefPoint
from ..physics import state as S
from ..physics.params import QuadParams
from ..physics.plant import Plant, rotor_speeds

ROTOR = (1, 2, 3, 4)

LOG_COLUMNS = (
    ["t"]
    + list(S.NAMES)
    + ["x_r", "y_r", "z_r"]
    + ["phi_r", "theta_r", "psi_r"]
    + ["T_r"]
    + [f"Omega{j}" for j in ROTOR]
    + [f"Omega{j}_r" for j in ROTOR]
    + ["T", "tau_phi", "tau_theta", "tau_psi"]
    + ["tau_phi_r", "tau_theta_r", "tau_psi_r"]
    + ["d1", "d2", "d3", "norm_d", "fdi_detected", "fdi_rotor"]
    + ["mode_rotor", "mode_alpha", "stuck_rotor_true", "stuck_alpha_true"]
    + ["nmpc_ok", "nmpc_fallback", "nmpc_iterations"]
    + ["nmpc_update_ms", "nmpc_solve_ms", "nmpc_load_ms", "nmpc_ms"]
)
"""Columns of ``log.csv``, one row per attitude step: SI units, angles in rad, rotor speeds in rpm.

``x_r, y_r, z_r`` are the reference trajectory at ``t``; ``phi_r, theta_r, T_r`` are the
FL references in force (held at the position rate, D12). ``Omega1..4``: the actual rotor
speeds; with the paper's instant rotors those of the coming attitude period (constant over
it), with lagged rotors (``vehicle.tau_m > 0``) those at ``t``.
"""

FDI_COLUMNS = (
    ["t"]
    + ["tau_p_phi", "tau_p_theta", "tau_p_psi"]
    + ["tau_phi", "tau_theta", "tau_psi"]
    + ["d1", "d2", "d3", "norm_d", "detected", "rotor"]
)
"""Columns of ``fdi.csv``: observer (32) and actual torques [N m], residual (34) [rpm^2]."""


def _named(names, values) -> dict:
    return dict(zip(names, np.asarray(values, dtype=float).tolist(), strict=True))


def control_row(rec: AttitudeRecord, x: np.ndarray, ref_now: RefPoint, plant: Plant,
                params: QuadParams) -> dict:  # fmt: skip
    """One row of ``log.csv`` (keys :data:`LOG_COLUMNS`) for the attitude step ``rec``.

    ``x`` is the true state at the step, ``ref_now`` the reference at its time.
    """
    cmd, mode, fdi = rec.command, rec.mode, rec.fdi
    if plant.tau_m > 0.0:  # lagged rotors: their actual speeds at the step
        speeds = plant.speeds
    else:  # instant rotors: (7)-(10) applied to the new references, held over the period
        speeds = rotor_speeds(cmd.speeds_ref, params.Omega_max, plant.stuck_rotor,
                              plant.stuck_speed)
    u = params.M @ speeds**2  # actual thrust and torques (11)
    d = np.zeros(3) if fdi is None else fdi.d
    row = {"t": rec.t, **_named(S.NAMES, x), **_named(("x_r", "y_r", "z_r"), ref_now.pos)}
    row.update(phi_r=rec.position.phi, theta_r=rec.position.theta, psi_r=ref_now.psi,
               T_r=rec.position.T)  # fmt: skip
    row.update(_named([f"Omega{j}" for j in ROTOR], speeds))
    row.update(_named([f"Omega{j}_r" for j in ROTOR], cmd.speeds_ref))
    row.update(_named(("T", "tau_phi", "tau_theta", "tau_psi"), u))
    row.update(_named(("tau_phi_r", "tau_theta_r", "tau_psi_r"), cmd.tau))
    row.update(_named(("d1", "d2", "d3"), d))
    row["norm_d"] = 0.0 if fdi is None else fdi.norm_d
    row["fdi_detected"] = False if fdi is None else bool(fdi.detected)
    row["fdi_rotor"] = 0 if fdi is None else int(fdi.rotor or 0)
    row["mode_rotor"] = int(mode.rotor or 0)
    row["mode_alpha"] = (np.sqrt(mode.Omega_alpha_sq) / params.Omega_max
                         if mode.is_fault else np.nan)  # fmt: skip
    row["stuck_rotor_true"] = int(plant.stuck_rotor or 0)
    row["stuck_alpha_true"] = (plant.stuck_speed / params.Omega_max
                               if plant.stuck_rotor else np.nan)  # fmt: skip
    tm = cmd.timing
    row.update(nmpc_ok=bool(cmd.ok), nmpc_fallback=bool(cmd.fallback),
               nmpc_iterations=int(cmd.iterations), nmpc_update_ms=1e3 * tm.update_s,
               nmpc_solve_ms=1e3 * tm.solve_s, nmpc_load_ms=1e3 * tm.load_s,
               nmpc_ms=1e3 * tm.total_s)  # fmt: skip
    return row


def fdi_frame(samples: list[tuple[FDIOutput, np.ndarray]], params: QuadParams) -> pd.DataFrame:
    """``fdi.csv`` (columns :data:`FDI_COLUMNS`) from the FDI samples of a run.

    Each sample comes with the rotor speeds applied over the last plant step of
    its period [rpm]; their torques (11) are the truth the observer (32) estimates.
    Built once at the end of a run: at 1 kHz a row object per sample would cost
    more than the FDI itself.
    """
    if not samples:
        return pd.DataFrame(columns=FDI_COLUMNS)
    outs = [o for o, _ in samples]
    tau_true = np.array([(params.M @ a**2)[1:] for _, a in samples])
    cols = {"t": [o.t for o in outs]}
    cols.update(zip(("tau_p_phi", "tau_p_theta", "tau_p_psi"),
                    np.array([o.tau_p for o in outs]).T, strict=True))  # fmt: skip
    cols.update(zip(("tau_phi", "tau_theta", "tau_psi"), tau_true.T, strict=True))
    cols.update(zip(("d1", "d2", "d3"), np.array([o.d for o in outs]).T, strict=True))
    cols["norm_d"] = [o.norm_d for o in outs]
    cols["detected"] = [bool(o.detected) for o in outs]
    cols["rotor"] = [o.rotor or 0 for o in outs]
    return pd.DataFrame(cols, columns=FDI_COLUMNS)
