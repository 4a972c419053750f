"""The NMPC NLPs written directly in CasADi SX: the floor of any IPOPT path here.

Same problem as :mod:`quadftc_pyomo.nmpc.model` (docs/nmpc.md): scaled torques
(D3), Euler prediction (18) with the corrected (18b) (D2), cost reading D4
(state cost over s = 1..N, increments from u(-1) through u(N-1)), sets
(20)/(25) at s = 0..N-1, pitch bound D13, yaw torque of the fault model from
(26). Two substitutions make it leaner than the Pyomo model without changing
its solution: eta(0), omega(0) are the parameters themselves (no initial-
condition equalities) and the yaw torque (26) is an expression, not a
variable. Decision vector, stage by stage: ``[u(s), eta(s+1), omega(s+1)]``.
Warm start: the previous primal and dual solution shifted one stage (last
stage kept), with the same IPOPT and nlpsol options as the ``persistent`` path;
the solvers are called through ``Function.buffer()`` on arrays bound once.
"""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from .. import allocation as al
from ..config import IpoptSettings, NMPCSettings
from ..nmpc.model import PITCH_BOUND, euler_step
from ..nmpc.solvers import ACCEPTED, bind_buffers, ipopt_options
from ..params import FaultAllocation, QuadParams
from .paths import StepOutcome
from .sequence import Problem


def _rhs_sx(params: QuadParams, dt: float, eta, omega, tau):
    """Euler step (18) in SX; ``tau`` in N m."""
    phi, theta = eta[0], eta[1]
    wx, wy, wz = omega[0], omega[1], omega[2]
    sp, cp, ct, tt = ca.sin(phi), ca.cos(phi), ca.cos(theta), ca.tan(theta)
    rate = ca.vertcat(
        wx + sp * tt * wy + cp * tt * wz, cp * wy - sp * wz, (sp * wy + cp * wz) / ct
    )  # W(eta) omega, (4)
    Jx, Jy, Jz = params.Jx, params.Jy, params.Jz
    gyro = ca.vertcat((Jy - Jz) * wy * wz, (Jz - Jx) * wz * wx, (Jx - Jy) * wx * wy)
    J = ca.DM([Jx, Jy, Jz])
    return eta + dt * rate, omega + dt * (gyro + tau) / J  # (18a), (18b) corrected (D2)


class DirectNMPC:
    """Healthy (19)-(20) or fault (23)-(28) NMPC as a hand-written CasADi NLP.

    Parameters
    ----------
    params : QuadParams
    settings : NMPCSettings
        Horizon, weights, prediction step.
    ipopt : IpoptSettings
    kind : {"healthy", "fault"}
    rotor : int
        Stuck rotor (1-based) for ``kind="fault"``.
    """

    name = "direct_casadi"

    def __init__(
        self,
        params: QuadParams,
        settings: NMPCSettings,
        ipopt: IpoptSettings,
        kind: str,
        rotor: int = 4,
    ) -> None:
        self.params = params
        self.kind = kind
        self.fault = kind == "fault"
        self.fa = FaultAllocation.for_rotor(params, rotor) if self.fault else None
        self.horizon = N = int(settings.horizon)
        self.dt = float(settings.dt)
        self.n_c = n_c = 2 if self.fault else 3
        if settings.n_axes != n_c:
            raise ValueError(f"{kind} NMPC needs {n_c} weights, got {settings.n_axes}")
        ts = params.torque_scale
        self.ts = ts

        # ---- decision variables and parameters
        nb = n_c + 6  # one stage block: u(s), eta(s+1), omega(s+1)
        self.nb = nb
        w = ca.SX.sym("w", N * nb)
        p = ca.SX.sym("p", 6 + 2 * n_c + 2)  # eta0, omega0, eta_ref, T_r, u_prev, Oa^2
        eta0, omega0 = p[0:3], p[3:6]
        ref, T_r = p[6 : 6 + n_c], p[6 + n_c]
        u_prev, Oa = p[7 + n_c : 7 + 2 * n_c], p[7 + 2 * n_c]
        U = [w[s * nb : s * nb + n_c] for s in range(N)]
        ETA = [eta0] + [w[s * nb + n_c : s * nb + n_c + 3] for s in range(N)]
        OMEGA = [omega0] + [w[s * nb + n_c + 3 : (s + 1) * nb] for s in range(N)]

        # ---- torque sets (20)/(25) as G0 T_r - g_a Oa^2 + B u in [0, 1]
        if self.fault:
            fa = self.fa
            G = fa.M_hat_not_i_inv / params.Omega_max_sq
            g_alpha = G @ fa.M_hat_i
            k = fa.yaw_gain
            c_alpha = 4.0 * fa.M4_i  # (26)
        else:
            G = params.M_inv / params.Omega_max_sq
            g_alpha = np.zeros(G.shape[0])
        B = G[:, 1:] * ts[:n_c]

        # ---- dynamics, constraints, objective
        g, lbg, ubg = [], [], []
        f = 0
        Q, R = settings.Q_eta, settings.Q_dtau
        for s in range(N):
            tau_c = U[s] * ca.DM(ts[:n_c])
            if self.fault:
                yaw = c_alpha * Oa + k[0] * T_r + k[1] * tau_c[0] + k[2] * tau_c[1]  # (26)
                tau = ca.vertcat(tau_c, yaw)
            else:
                tau = tau_c
            e_next, w_next = _rhs_sx(params, self.dt, ETA[s], OMEGA[s], tau)  # (18)
            g += [ETA[s + 1] - e_next, OMEGA[s + 1] - w_next]
            lbg += [0.0] * 6
            ubg += [0.0] * 6
            g.append(ca.DM(G[:, 0]) * T_r - ca.DM(g_alpha) * Oa + ca.mtimes(ca.DM(B), U[s]))
            lbg += [0.0] * G.shape[0]  # (20)/(25)
            ubg += [1.0] * G.shape[0]
            prev = u_prev if s == 0 else U[s - 1]
            for c in range(n_c):
                f += Q[c] * (ETA[s + 1][c] - ref[c]) ** 2  # state cost, s = 1..N (D4)
                f += R[c] * (U[s][c] - prev[c]) ** 2  # increments from u(-1) (D4)
        self.ng_stage = 6 + G.shape[0]
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        lbx = np.full(N * nb, -np.inf)
        ubx = np.full(N * nb, np.inf)
        pitch = np.arange(N) * nb + n_c + 1
        lbx[pitch], ubx[pitch] = -PITCH_BOUND, PITCH_BOUND  # D13
        self.lbx, self.ubx = lbx, ubx
        self.nlp = {"x": w, "p": p, "f": f, "g": ca.vertcat(*g)}
        base = {"print_time": False, "error_on_fail": False, "calc_lam_p": False}
        cold = ca.nlpsol(f"direct_{kind}_cold", "ipopt", self.nlp,
                         {**base, "ipopt": ipopt_options(ipopt, False)})  # fmt: skip
        warm = ca.nlpsol(f"direct_{kind}_warm", "ipopt", self.nlp,
                         {**base, "ipopt": ipopt_options(ipopt, True)})  # fmt: skip
        self._shift_x = self._shift(N, nb)
        self._shift_g = self._shift(N, self.ng_stage)

        # ---- arrays bound once to the solvers' buffers: no DM conversion per step
        nx, ng = N * nb, len(lbg)
        self._x0, self._p = np.zeros(nx), np.zeros(p.numel())
        self._lam_x0, self._lam_g0 = np.zeros(nx), np.zeros(ng)
        self._x, self._f, self._g = np.zeros(nx), np.zeros(1), np.zeros(ng)
        self._lam_x, self._lam_g, self._lam_p = np.zeros(nx), np.zeros(ng), np.zeros(p.numel())
        ins = {"x0": self._x0, "p": self._p, "lbx": self.lbx, "ubx": self.ubx, "lbg": self.lbg,
               "ubg": self.ubg, "lam_x0": self._lam_x0, "lam_g0": self._lam_g0}  # fmt: skip
        outs = {"x": self._x, "f": self._f, "g": self._g, "lam_x": self._lam_x,
                "lam_g": self._lam_g, "lam_p": self._lam_p}  # fmt: skip
        self._fns = [(fn, *bind_buffers(fn, ins, outs)) for fn in (cold, warm)]
        self._has_warm = False
        self.last_x: np.ndarray | None = None
        self.info = {"path": self.name, "route": "casadi.nlpsol(ipopt) on a hand-written SX NLP"}

    @staticmethod
    def _shift(N: int, nb: int) -> np.ndarray:
        """Index map: stage block s takes block s+1, the last block is kept."""
        blocks = np.minimum(np.arange(N) + 1, N - 1)
        return (blocks[:, None] * nb + np.arange(nb)[None, :]).ravel()

    def reset(self) -> None:
        """Next solve starts cold, from a rollout holding u(-1)."""
        self._has_warm = False

    def rollout(self, pr: Problem) -> np.ndarray:
        """Cold-start guess: hold u(-1) and roll out (18), stopped near the pitch bound."""
        ts, n_c, N, nb = self.ts, self.n_c, self.horizon, self.nb
        tau = np.zeros(3)
        tau[:n_c] = pr.u_prev * ts[:n_c]
        if self.fault:
            tau[2] = al.uncontrolled_yaw_torque(self.fa, pr.T_r, tau[:2], pr.Omega_alpha_sq)
        x0 = np.empty(N * nb)
        eta, omega = np.asarray(pr.eta, float), np.asarray(pr.omega, float)
        for s in range(N):
            e, w = euler_step(self.params, self.dt, eta, omega, tau)
            if not np.all(np.isfinite(e)) or abs(e[1]) > 0.95 * PITCH_BOUND:
                e, w = eta, omega
            x0[s * nb : s * nb + n_c] = pr.u_prev
            x0[s * nb + n_c : s * nb + n_c + 3] = e
            x0[s * nb + n_c + 3 : (s + 1) * nb] = w
            eta, omega = e, w
        return x0

    def solve(self, pr: Problem) -> StepOutcome:
        """One NMPC step on problem ``pr``; torques in scaled units."""
        t0 = time.perf_counter()
        n_c, p = self.n_c, self._p
        p[0:3], p[3:6] = pr.eta, pr.omega
        p[6 : 6 + n_c], p[6 + n_c] = pr.eta_ref, pr.T_r
        p[7 + n_c : 7 + 2 * n_c], p[7 + 2 * n_c] = pr.u_prev, pr.Omega_alpha_sq
        if self._has_warm:  # previous primal-dual solution shifted one stage
            np.take(self._x, self._shift_x, out=self._x0)
            np.take(self._lam_x, self._shift_x, out=self._lam_x0)
            np.take(self._lam_g, self._shift_g, out=self._lam_g0)
            _, buf, run = self._fns[1]
        else:
            self._x0[:] = self.rollout(pr)
            _, buf, run = self._fns[0]
        t1 = time.perf_counter()
        run()
        stats = buf.stats()
        t2 = time.perf_counter()
        status = stats["return_status"]
        ok = status in ACCEPTED
        self._has_warm = ok
        self.last_x = self._x
        u0 = self._x[:n_c].copy()
        t3 = time.perf_counter()
        return StepOutcome(
            ok=ok, status=status, iterations=int(stats["iter_count"]), u=u0,
            total_ms=1e3 * (t3 - t0), update_ms=1e3 * (t1 - t0), solve_ms=1e3 * (t2 - t1),
            load_ms=1e3 * (t3 - t2),
        )  # fmt: skip
