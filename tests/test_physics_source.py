"""One source for the vehicle's physics: a made-up disturbance torque moves every consumer
that models it, the table names the ones that do not, and dynamics.py is the paper's model."""

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np
import pytest

from quadftc_pyomo.control.fdi import FDI, FDI_PROVIDES
from quadftc_pyomo.control.modes import Mode
from quadftc_pyomo.control.nmpc.controller import AttitudeController
from quadftc_pyomo.control.nmpc.model import build_healthy_model, euler_step, rollout_guess
from quadftc_pyomo.control.position import PositionController
from quadftc_pyomo.control.trajectory import Trajectory
from quadftc_pyomo.docgen import physics_table
from quadftc_pyomo.physics import dynamics as dy
from quadftc_pyomo.physics.consumers import PARTS, all_consumers, declare
from quadftc_pyomo.physics.params import QuadParams
from quadftc_pyomo.physics.plant import Plant
from quadftc_pyomo.physics.state import OMEGA, make_state
from quadftc_pyomo.spec.config import ControllerSettings, PositionGains
from quadftc_pyomo.studies.bench.direct_casadi import rhs_sx
from quadftc_pyomo.studies.feasibility import demand
from tests.support import paper_model as pm


# ---------------------------------------------------------------- the made-up term, in one place
@dataclass(frozen=True)
class PushTorque(dy.Term):
    """A constant body torque: needs nothing, so every consumer with (3b) can model it."""

    name: ClassVar[str] = "test_push_torque"
    needs: ClassVar[frozenset] = frozenset()
    doc: ClassVar[str] = "a constant body torque (test only)"
    tau: tuple = (2e-4, -1e-4, 2e-5)  # [N m], ~2 % of a rotor's roll torque

    def torque(self, ops, p, ctx):
        return self.tau


P = QuadParams()
PUSHED = QuadParams(terms=(PushTorque(),))
TAU = np.array(PushTorque().tau)
HOVER_SQ = np.full(4, P.Omega_hover**2)


# ---------------------------------------------------------------- each consumer
def test_the_plant_feels_the_torque():
    moved = {}
    for name, params in (("paper", P), ("pushed", PUSHED)):
        plant = Plant(params, make_state())
        for _ in range(10):
            plant.step(np.full(4, P.Omega_hover))
        moved[name] = plant.x[OMEGA].copy()
    np.testing.assert_allclose(moved["paper"], 0.0, atol=1e-12)  # hover: at rest
    # a constant torque from rest: omega ~ J^-1 tau t after 10 ms (gyroscopic ~1e-4 of it)
    np.testing.assert_allclose(moved["pushed"], TAU / [P.Jx, P.Jy, P.Jz] * 0.01, rtol=1e-3)


def _fdi_residual(fdi_params: QuadParams, plant_params: QuadParams, periods: int = 3):
    """Fly the plant at hover speeds and feed its rates to an FDI that knows ``fdi_params``."""
    plant = Plant(plant_params, make_state())
    fdi = FDI(fdi_params, dt_fdi=0.01, omega0=np.zeros(3))
    out = None
    for k in range(1, periods + 1):
        for _ in range(10):
            plant.step(np.full(4, P.Omega_hover))
        out = fdi.update(0.01 * k, plant.x[OMEGA].copy(), HOVER_SQ)
    return out


def test_the_fdi_models_the_torque_and_its_residual_does_not_pick_it_up():
    assert PushTorque.needs <= FDI_PROVIDES
    blind = _fdi_residual(P, PUSHED)  # the FDI does not know the term: the residual shows it
    seeing = _fdi_residual(PUSHED, PUSHED)  # it does: the term is taken off before (34)
    assert seeing.norm_d < 1e-3 * blind.norm_d  # what is left: the gyroscopic over a period
    assert seeing.norm_d < 1e-3 * seeing_threshold()
    norm = np.array([1 / (P.L * P.K_T), 1 / (P.L * P.K_T), 1 / P.b])
    np.testing.assert_allclose(blind.d, norm * TAU, rtol=1e-3)  # (33): the torque, normalised
    # the observed torque (32) is the same; the modelled share is the difference
    np.testing.assert_allclose(blind.tau_p - seeing.tau_p, TAU, rtol=1e-9)


def seeing_threshold() -> float:
    return FDI(P, dt_fdi=0.01).gamma


def test_the_numpy_rollout_predicts_the_torque():
    eta, omega, tau = np.array([0.1, -0.05, 0.3]), np.array([0.2, 0.1, -0.3]), np.zeros(3)
    e0, w0 = euler_step(P, 0.01, eta, omega, tau)
    e1, w1 = euler_step(PUSHED, 0.01, eta, omega, tau)
    np.testing.assert_array_equal(e0, e1)  # (18a) does not see a torque within one step
    np.testing.assert_allclose(w1 - w0, 0.01 * TAU / [P.Jx, P.Jy, P.Jz], rtol=1e-9)
    m = build_healthy_model(P, ControllerSettings().healthy)
    g0 = rollout_guess(P, m, eta, omega, np.zeros(3), P.m * P.g)
    g1 = rollout_guess(PUSHED, m, eta, omega, np.zeros(3), P.m * P.g)
    assert np.max(np.abs(g1["omega"][1:] - g0["omega"][1:])) > 1e-3


def _solve(params: QuadParams, path: str, mode: Mode):
    ctrl = AttitudeController(params, ControllerSettings(solver=path))
    eta, omega = np.zeros(3), np.zeros(3)
    cmd = ctrl.step(mode, eta, omega, np.zeros(3), P.m * P.g)
    assert cmd.ok, cmd.status
    return cmd.tau


@pytest.mark.parametrize("path", ["persistent", "sqp"])
@pytest.mark.parametrize("fault", [False, True])
def test_the_solved_nmpcs_counter_the_torque(path, fault):
    """On the real solve paths, the first torque of the solved model leans against the push."""
    mode = Mode(rotor=4, Omega_alpha_sq=P.Omega_hover**2) if fault else Mode()
    plain, pushed = _solve(P, path, mode), _solve(PUSHED, path, mode)
    n = 2 if fault else 3  # under fault the yaw torque is (26), not a decision
    np.testing.assert_allclose(plain[:n], 0.0, atol=1e-9)  # at rest on the reference
    # the push would roll, pitch (and yaw) the vehicle off: the NMPC answers against it
    assert np.all(np.sign(pushed[:n] - plain[:n]) == -np.sign(TAU[:n]))
    assert np.all(np.abs(pushed[:n] - plain[:n]) > 0.1 * np.abs(TAU[:n]))


def test_the_casadi_benchmark_predicts_the_torque():
    eta, omega, tau = ca.DM([0.1, -0.05, 0.3]), ca.DM([0.2, 0.1, -0.3]), ca.DM.zeros(3)
    _, w0 = rhs_sx(P, 0.01, eta, omega, tau)
    _, w1 = rhs_sx(PUSHED, 0.01, eta, omega, tau)
    np.testing.assert_allclose(np.array(w1 - w0).ravel(), 0.01 * TAU / [P.Jx, P.Jy, P.Jz],
                               rtol=1e-9)  # fmt: skip


def test_the_feasibility_demand_leaves_the_torque_to_the_term():
    traj = Trajectory([0.0, 0.0, 1.0], [], 5.0, "hover")
    t = np.linspace(0.0, 1.0, 5)
    plain, pushed = demand(P, traj, t), demand(PUSHED, traj, t)
    np.testing.assert_array_equal(plain.T, pushed.T)
    np.testing.assert_allclose(pushed.u[:, 1:] - plain.u[:, 1:], -np.tile(TAU, (5, 1)),
                               rtol=1e-12)  # fmt: skip


def test_the_position_inversion_does_not_model_a_torque_and_the_table_says_so():
    consumers = all_consumers()
    pos = consumers["position inversion"]
    assert not pos.models(PushTorque) and pos.terms(PUSHED) == ()
    ref = Trajectory([0.0, 0.0, 1.0], [], 5.0, "hover")(0.3)
    x = make_state(pos=[0.1, -0.2, 0.9])
    a = PositionController(P, PositionGains())(x, ref)
    b = PositionController(PUSHED, PositionGains())(x, ref)
    assert (a.T, a.phi, a.theta) == (b.T, b.phi, b.theta)
    table = physics_table.render_table(consumers, {PushTorque.name: PushTorque})
    row = next(line for line in table.splitlines() if "test_push_torque" in line)
    cells = [c.strip() for c in row.strip("|").split("|")][1:]
    by_name = dict(zip(consumers, cells, strict=True))
    assert by_name["position inversion"].startswith("no (torque:")
    assert {n for n, c in by_name.items() if c == "yes"} == set(consumers) - {"position inversion"}


def test_every_consumer_answers_for_the_term_as_its_code_does():
    expected = {"plant", "FDI observer", "healthy NMPC", "fault NMPC", "numpy rollout",
                "SQP/persistent NLP", "CasADi benchmark", "feasibility",
                # the options of docs/rotor_drag.md, "The controller's side"
                "FDI observer, fdi.model_terms", "healthy NMPC, controller.model_terms",
                "fault NMPC, controller.model_terms"}  # fmt: skip
    consumers = all_consumers()
    assert set(consumers) == expected | {"position inversion"}
    for name, c in consumers.items():
        assert c.terms(PUSHED) == ((PushTorque(),) if name in expected else ())
        assert c.terms(P) == ()


@dataclass(frozen=True)
class WindForce(dy.Term):
    """A world force needing the velocity: the attitude consumers cannot model it."""

    name: ClassVar[str] = "test_wind"
    needs: ClassVar[frozenset] = frozenset({"vel"})
    k: float = 0.01  # [N s/m]

    def force(self, ops, p, ctx):
        return tuple(-self.k * v for v in ctx.vel)


def test_a_velocity_force_is_modelled_by_the_plant_the_position_inversion_and_feasibility():
    consumers = all_consumers()
    yes = {n for n, c in consumers.items() if c.models(WindForce)}
    assert yes == {"plant", "position inversion", "feasibility"}
    assert "needs vel" in consumers["healthy NMPC"].why_not(WindForce)
    # the feasibility demand's thrust is ||m (acc + g e_z) - F|| with F at the reference velocity
    from quadftc_pyomo.control.trajectory import make_trajectory
    from quadftc_pyomo.spec.scenario import scenario_from_dict
    from quadftc_pyomo.studies import feasibility as F

    traj = make_trajectory(scenario_from_dict({"name": "w", "duration": 5.0,
                                               "trajectory": {"kind": "paper"}}).trajectory, 5.0)
    t = np.array([1.0, 1.5])
    ref = [traj(float(tk)) for tk in t]
    need = np.array([[r.acc[0], r.acc[1], r.acc[2] + P.g] for r in ref]) * P.m
    drag = np.array([[-0.01 * v for v in r.vel] for r in ref])
    assert np.abs(drag).max() > 1e-3  # the reference moves there
    got = F.demand(QuadParams(terms=(WindForce(),)), traj, t).u
    np.testing.assert_allclose(got[:, 0], np.linalg.norm(need - drag, axis=1), rtol=1e-12)
    np.testing.assert_array_equal(got[:, 1:], F.demand(P, traj, t).u[:, 1:])  # no torque
    windy = QuadParams(terms=(WindForce(),))
    ref = Trajectory([0.0, 0.0, 1.0], [], 5.0, "hover")(0.3)
    x = make_state(pos=[0.0, 0.0, 1.0], vel=[1.0, 0.0, 0.0])
    v0 = PositionController(P, PositionGains()).virtual_acceleration(x, ref)
    v1 = PositionController(windy, PositionGains()).virtual_acceleration(x, ref)
    np.testing.assert_allclose(v1 - v0, [0.01 / P.m, 0.0, 0.0], rtol=1e-12)  # asks to push on


def test_a_declaration_must_say_why_it_skips_a_part():
    with pytest.raises(ValueError, match="say why"):
        declare("nobody", "", __name__, provides=(), uses=("mixer",))
    with pytest.raises(ValueError, match="subset"):
        declare("nobody", "", __name__, provides=("wind",), uses=tuple(PARTS))


def test_committed_physics_md_is_up_to_date():
    # regenerate with `make docs`
    assert physics_table.main(["--check"]) == 0


# ---------------------------------------------------------------- dynamics.py against the paper
RNG = np.random.default_rng(21)
ETA = RNG.uniform(-0.6, 0.6, 3)
W = RNG.uniform(-2.0, 2.0, 3)
Q = QuadParams(Jx=1.1e-5, Jy=1.6e-5, Jz=2.4e-5, L=0.07)  # asymmetric: J and rows distinguished


def test_mixer_is_the_papers_configuration_matrix():
    sq = RNG.uniform(0.0, Q.Omega_max_sq, 4)
    np.testing.assert_allclose(dy.mixer_matrix(Q), pm.config_matrix(Q), rtol=1e-14)
    T, tau = pm.wrench(Q, sq)
    np.testing.assert_allclose(dy.mixer(Q, sq), [T, *tau], rtol=1e-12)


def test_translation_euler_rates_and_rotation_are_the_papers_matrix_forms():
    T, force = 0.3, (0.01, -0.02, 0.005)
    R = pm.rotation(ETA)
    acc = R @ [0.0, 0.0, T] / Q.m - [0.0, 0.0, Q.g]  # (1b)
    np.testing.assert_allclose(dy.translation(dy.NUMPY, Q, ETA, T), acc, rtol=1e-12)
    np.testing.assert_allclose(dy.translation(dy.FLOAT, Q, ETA.tolist(), T, force),
                               acc + np.array(force) / Q.m, rtol=1e-12)  # fmt: skip
    np.testing.assert_allclose(dy.thrust_axis(dy.NUMPY, ETA), R[:, 2], rtol=1e-14)
    np.testing.assert_allclose(dy.euler_rates(dy.FLOAT, ETA.tolist(), W.tolist()),
                               pm.euler_rates(ETA, W), rtol=1e-12)  # fmt: skip
    tau = RNG.uniform(-1e-3, 1e-3, 3)
    np.testing.assert_allclose(dy.rotation(Q, W, tau), pm.body_accel(Q, W, tau), rtol=1e-12)
    np.testing.assert_allclose(dy.torque_from_rates(Q, W, pm.body_accel(Q, W, tau)), tau,
                               rtol=1e-9)  # fmt: skip


def test_invert_translation_undoes_translation():
    T, phi, theta = dy.invert_translation(dy.FLOAT, Q, (0.8, -1.1, 0.4), 0.5)
    np.testing.assert_allclose(dy.translation(dy.FLOAT, Q, (phi, theta, 0.5), T),
                               (0.8, -1.1, 0.4), atol=1e-12)  # fmt: skip
    Tn, phin, thetan = dy.invert_translation(dy.NUMPY, Q, (np.array([0.8]), np.array([-1.1]),
                                                          np.array([0.4])), np.array([0.5]))
    np.testing.assert_array_equal([Tn[0], phin[0], thetan[0]], [T, phi, theta])


def test_rhs_is_the_papers_xdot_and_adds_terms():
    x = np.concatenate([RNG.uniform(-1, 1, 6), ETA, W])
    speeds = RNG.uniform(0.3, 0.9, 4) * Q.Omega_max
    wrench = dy.mixer(Q, (speeds**2).tolist())
    np.testing.assert_allclose(dy.rhs(dy.FLOAT, Q, x.tolist(), wrench), pm.xdot(Q, x, speeds),
                               rtol=1e-10, atol=1e-12)  # fmt: skip
    pushed = np.array(dy.rhs(dy.FLOAT, Q, x.tolist(), wrench, (PushTorque(),)))
    plain = np.array(dy.rhs(dy.FLOAT, Q, x.tolist(), wrench))
    np.testing.assert_allclose(pushed[9:] - plain[9:], TAU / [Q.Jx, Q.Jy, Q.Jz], rtol=1e-9)
    np.testing.assert_array_equal(pushed[:9], plain[:9])


def test_a_term_kind_is_registered_once():
    assert dy.adds(PushTorque) == {"torque"} and dy.adds(WindForce()) == {"force"}
    with pytest.raises(TypeError):
        dy.register_term(int)
    try:
        dy.register_term(PushTorque)
        assert dy.TERM_KINDS["test_push_torque"] is PushTorque
        dy.register_term(PushTorque)  # the same class again is fine

        @dataclass(frozen=True)
        class Other(dy.Term):
            name: ClassVar[str] = "test_push_torque"

        with pytest.raises(ValueError, match="two Term classes"):
            dy.register_term(Other)
    finally:
        dy.TERM_KINDS.pop("test_push_torque", None)
