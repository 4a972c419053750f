"""Curated plausible bugs, planted one at a time: each must be killed by a unit-level test.

Each mutant is a one-line change of the package's source text, applied to a copy
of the tree in a temporary folder; the tests named for it run there in a
subprocess and must fail. The committed-results regression
(``tests/test_reproduce.py``) is never among them: it compares against results
the code itself generated, so a bug would pass it after the next
``make reproduce``. The list holds every survivor class of issue 13 and a few
more; ``make mutants`` (results/mutation.md) is the exhaustive counterpart.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import NamedTuple

import pytest

ROOT = Path(__file__).resolve().parent.parent
COPIED = ("quadftc_pyomo", "tests", "scenarios", "examples", "pyproject.toml")
REGRESSION = "tests/test_reproduce.py"


class Mutant(NamedTuple):
    """One planted bug: ``old`` (exactly once in ``path``) replaced by ``new``."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


A, S, T = "tests/test_asymmetric_vehicle.py", "tests/test_sample_times.py", "tests/test_fdi.py"
MUTANTS = (
    # ---- the survivor classes of issue 13
    Mutant("plant_Jx_Jy_swapped", "quadftc_pyomo/plant.py",
           "def _rhs(x, m_inv, g, Jx, Jy, Jz,", "def _rhs(x, m_inv, g, Jy, Jx, Jz,", (A,)),
    Mutant("safe_command_always_towards_zero", "quadftc_pyomo/nmpc/controller.py",
           "if np.all(c > ZERO_MARGIN * self.params.Omega_max_sq):", "if True:",
           ("tests/test_safe_command.py",)),
    Mutant("divergence_check_ignores_pitch", "quadftc_pyomo/outcome.py",
           "max(abs(x[_PHI]), abs(x[_THETA]))", "abs(x[_PHI])",
           ("tests/test_ftc.py::test_exit_check_stops_on_each_axis",)),
    Mutant("observer_divides_by_fixed_1ms", "quadftc_pyomo/fdi.py",
           "observe_torque(self._J, w, self._omega_prev, self.dt_fdi)",
           "observe_torque(self._J, w, self._omega_prev, 1e-3)", (S, A)),
    Mutant("delay_from_the_first_fault", "quadftc_pyomo/summary.py",
           '(first["t"] - f["t"]) if first', '(first["t"] - fault_truth[0]["t"]) if first',
           ("tests/test_fault_matching.py",)),
    Mutant("matching_not_bounded_by_next_fault", "quadftc_pyomo/summary.py",
           'if f["t"] <= d["t"] < t_next]', 'if f["t"] <= d["t"]]',
           ("tests/test_fault_matching.py",)),
    Mutant("fdi_sample_stamped_at_period_start", "quadftc_pyomo/ftc.py",
           "self.fdi.update(meas.t, ",
           "self.fdi.update(meas.t - self.schedule.k_fdi * self.schedule.dt, ", (S,)),
    Mutant("nmpc_euler_step_doubled", "quadftc_pyomo/nmpc/model.py",
           "m.dt = dt  # [s] Delta t of (18)", "m.dt = dt = 2 * dt  # [s] Delta t of (18)", (S,)),
    Mutant("nmpc_horizon_off_by_one", "quadftc_pyomo/nmpc/model.py",
           "N = int(settings.horizon)\n    ts = params.torque_scale\n    m = pyo.ConcreteModel("
           'name="healthy_nmpc")',
           "N = int(settings.horizon) + 1\n    ts = params.torque_scale\n    m = pyo.ConcreteModel("
           'name="healthy_nmpc")', (S,)),
    # ---- further plausible bugs in the same blocks
    Mutant("plant_gyroscopic_sign", "quadftc_pyomo/plant.py",
           "((Jz - Jx) * wz * wx + tt) / Jy", "((Jx - Jz) * wz * wx + tt) / Jy",
           (A, "tests/test_plant.py")),
    Mutant("params_J_inv_swapped", "quadftc_pyomo/params.py",
           "np.diag([1.0 / self.Jx, 1.0 / self.Jy, 1.0 / self.Jz])",
           "np.diag([1.0 / self.Jy, 1.0 / self.Jx, 1.0 / self.Jz])", (A,)),
    Mutant("fault_set_25_stuck_rotor_sign", "quadftc_pyomo/allocation.py",
           "base = G[:, 0] * T - G @ fa.M_hat_i * Omega_alpha_sq",
           "base = G[:, 0] * T + G @ fa.M_hat_i * Omega_alpha_sq", (A,)),
    Mutant("fdi_yaw_normalised_by_L_KT", "quadftc_pyomo/fdi.py",
           "1.0 / lkt, 1.0 / params.b])", "1.0 / lkt, 1.0 / lkt])", (A,)),
    Mutant("table_1_rotors_1_3_swapped", "quadftc_pyomo/fdi.py",
           "return 1 if same else 3", "return 3 if same else 1",
           (f"{T}::test_table_1_isolation",)),
    Mutant("estimate_43_wrong_sign", "quadftc_pyomo/fdi.py",
           "est = (-1.0) ** i *", "est = (-1.0) ** (i + 1) *",
           (f"{T}::test_estimate_2a_from_healthy",)),
    Mutant("mode_switch_taken_for_2b", "quadftc_pyomo/modes.py",
           "elif rotor == self.mode.rotor:", "elif rotor != self.mode.rotor:",
           (f"{T}::test_mode_manager_2a_2b_switch_closed_loop",)),
    Mutant("position_kp_kd_swapped", "quadftc_pyomo/position.py",
           "ref.acc + self.kp * (ref.pos - x[POS]) + self.kd * (ref.vel - x[VEL])",
           "ref.acc + self.kd * (ref.pos - x[POS]) + self.kp * (ref.vel - x[VEL])",
           ("tests/test_position_gains.py",)),  # the paper's kp = kd hides it
    Mutant("sensor_bias_not_added", "quadftc_pyomo/sensors.py",
           "v = v + self._bias[name]", "v = v",
           ("tests/test_sensors.py::test_each_channel_has_its_std_and_a_constant_bias",)),
    Mutant("exit_check_from_the_origin", "quadftc_pyomo/outcome.py",
           "(x[S.POS] - pos_ref).tolist()", "(x[S.POS] - 0.0 * pos_ref).tolist()",
           ("tests/test_exit_check.py",)),
    Mutant("log_torques_from_the_references", "quadftc_pyomo/logs.py",
           "u = params.M @ speeds**2", "u = params.M @ cmd.speeds_ref**2",
           ("tests/test_log_columns.py",)),
    Mutant("fdi_period_closes_at_step_0", "quadftc_pyomo/ftc.py",
           "return n > 0 and n % self.k_fdi == 0", "return n % self.k_fdi == 0",
           ("tests/test_ftc.py::test_schedule_runs_each_block_on_its_own_integer_period",)),
)


def _copy_tree(dest: Path) -> Path:
    dest.mkdir(parents=True)
    for name in COPIED:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
        else:
            shutil.copy2(src, dest / name)
    return dest


def _pytest(tree: Path, tests) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(tree), PYTHONDONTWRITEBYTECODE="1")
    return subprocess.run(
        [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
         "-W", "ignore::DeprecationWarning", *tests],
        cwd=tree, env=env, capture_output=True, text=True, timeout=300,
    )  # fmt: skip


def _plant(tree: Path, mutant: Mutant) -> None:
    path = tree / mutant.path
    text = path.read_text()
    assert text.count(mutant.old) == 1, f"{mutant.name}: text to mutate not found once in {path}"
    path.write_text(text.replace(mutant.old, mutant.new))


def _run_mutant(base: Path, mutant: Mutant | None) -> subprocess.CompletedProcess:
    """The mutant's tests on a copy of the tree with the mutant planted (None: all, unmutated)."""
    tree = _copy_tree(base / (mutant.name if mutant else "pristine"))
    if mutant is None:
        return _pytest(tree, sorted({t for m in MUTANTS for t in m.tests}))
    _plant(tree, mutant)
    return _pytest(tree, mutant.tests)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Every mutant's run, and the unmutated one under key None, two subprocesses at a time."""
    base = tmp_path_factory.mktemp("mutants")
    todo = [None, *MUTANTS]
    with ThreadPoolExecutor(max_workers=max(2, min(4, os.cpu_count() or 2))) as pool:
        done = pool.map(lambda m: _run_mutant(base, m), todo)
        return {(m.name if m else None): r for m, r in zip(todo, done, strict=True)}


def test_every_mutant_is_in_the_source_and_no_kill_rests_on_the_regression():
    for m in MUTANTS:
        assert (ROOT / m.path).read_text().count(m.old) == 1, m.name
        assert m.old != m.new and m.tests
        assert not any(t.startswith(REGRESSION) for t in m.tests), m.name


def test_the_selected_tests_pass_on_the_unmutated_copy(runs):
    # without this a mutant "killed" by a test that fails anyway would prove nothing
    res = runs[None]
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-2000:]


@pytest.mark.parametrize("mutant", MUTANTS, ids=lambda m: m.name)
def test_mutant_is_killed(mutant, runs):
    res = runs[mutant.name]
    # exit code 1: tests ran and failed (not 2-4: an error of the run or its collection)
    assert res.returncode == 1, (f"{mutant.name} survived (exit {res.returncode}):\n"
                                 + res.stdout[-3000:] + res.stderr[-2000:])  # fmt: skip
    assert " failed" in res.stdout
