"""The curated mutants: plausible bugs that the fast tier must kill, by behaviour.

Each names its target by import path and its change as a piece of Python
(:mod:`tests.support.planting`); ``tests`` are the fast-tier tests that must fail with
it planted, in this process. ``group`` says where it comes from: ``survivor`` (a
survivor class of mutmut's measurement), ``curated`` (a plausible bug of the same
blocks), ``planted`` (a bug planted by hand in a module mutmut did not cover) and
``swap`` (a slip mutmut does not make: swapped rows, signs, arguments).
No test of ``tests/test_reproduce.py`` (the committed-results regression) may be a
killer: it would accept the bug after the next ``make reproduce``.
"""

from __future__ import annotations

from .planting import Mutant, Replace

A = "tests/test_asymmetric_vehicle.py"
S = "tests/test_sample_times.py"
T = "tests/test_fdi.py"
PS = "tests/test_physics_source.py"
R = "tests/test_realistic_preset.py"

_ROTATION = "quadftc_pyomo.physics.dynamics:rotation"
_MIXER = "quadftc_pyomo.physics.dynamics:mixer"
_SAFE = "quadftc_pyomo.control.nmpc.controller:AttitudeController._safe"
_VACC = "quadftc_pyomo.control.position:PositionController.virtual_acceleration"
_DYN = "quadftc_pyomo.control.nmpc.model:_declare_dynamics"

SURVIVOR = (
    Mutant("plant_Jx_Jy_swapped", _ROTATION,
           Replace("((gx + tau[0]) / p.Jx, (gy + tau[1]) / p.Jy, (gz + tau[2]) / p.Jz)",
                   "((gx + tau[0]) / p.Jy, (gy + tau[1]) / p.Jx, (gz + tau[2]) / p.Jz)",
                   "p omega tau"), (A,)),
    Mutant("safe_command_always_towards_zero", _SAFE,
           Replace("np.all(c > ZERO_MARGIN * self.params.Omega_max_sq)", "True", "self A c"),
           ("tests/test_safe_command.py",)),
    Mutant("divergence_check_ignores_pitch", "quadftc_pyomo.loop.outcome:exit_check_floats",
           Replace("max(abs(v[_PHI]), abs(v[_THETA]))", "abs(v[_PHI])", "v pos_ref"),
           ("tests/test_ftc.py::test_exit_check_stops_on_each_axis",)),
    Mutant("observer_divides_by_fixed_1ms", "quadftc_pyomo.control.fdi:FDI.update",
           Replace("observe_torque(self.params, w, self._omega_prev, self.dt_fdi)",
                   "observe_torque(self.params, w, self._omega_prev, 1e-3)"), (S, A)),
    Mutant("delay_from_the_first_fault", "quadftc_pyomo.outputs.summary:_match_faults",
           Replace('first["t"] - f["t"]', 'first["t"] - fault_truth[0]["t"]', "fault_truth"),
           ("tests/test_fault_matching.py",)),
    Mutant("matching_not_bounded_by_next_fault", "quadftc_pyomo.outputs.summary:_match_faults",
           Replace('[d for d in detections if f["t"] <= d["t"] < t_next]',
                   '[d for d in detections if f["t"] <= d["t"]]', "fault_truth detections"),
           ("tests/test_fault_matching.py",)),
    Mutant("fdi_sample_stamped_at_period_start",
           "quadftc_pyomo.control.ftc:FaultTolerantController._fdi_sample",
           Replace("self.fdi.sample(meas.t, rates, mean_sq, rate_sq)",
                   "self.fdi.sample(meas.t - self.schedule.k_fdi * self.schedule.dt,"
                   " rates, mean_sq, rate_sq)", "self meas own"), (S,)),
    Mutant("nmpc_euler_step_doubled", _DYN,
           Replace("m.dt = dt", "m.dt = dt = 2 * dt", "m params dt"), (S,)),
    Mutant("nmpc_horizon_off_by_one", "quadftc_pyomo.control.nmpc.model:build_healthy_model",
           Replace("N = int(settings.horizon)", "N = int(settings.horizon) + 1",
                   "params settings"), (S,)),
)

CURATED = (
    Mutant("plant_gyroscopic_sign", "quadftc_pyomo.physics.dynamics:gyroscopic",
           Replace("(p.Jz - p.Jx) * wz * wx", "(p.Jx - p.Jz) * wz * wx", "p omega"),
           (A, "tests/test_plant.py")),
    Mutant("fault_set_25_stuck_rotor_sign", "quadftc_pyomo.control.allocation:fault_feasible_set",
           Replace("G[:, 0] * T - G @ fa.M_hat_i * Omega_alpha_sq",
                   "G[:, 0] * T + G @ fa.M_hat_i * Omega_alpha_sq",
                   "params fa T Omega_alpha_sq"), (A,)),
    Mutant("fdi_yaw_normalised_by_L_KT", "quadftc_pyomo.control.fdi:normalisation",
           Replace("np.array([1.0 / lkt, 1.0 / lkt, 1.0 / params.b])",
                   "np.array([1.0 / lkt, 1.0 / lkt, 1.0 / lkt])", "params"), (A,)),
    Mutant("table_1_rotors_1_3_swapped", "quadftc_pyomo.control.fdi:isolate",
           Replace("1 if same else 3", "3 if same else 1"), (f"{T}::test_table_1_isolation",)),
    Mutant("estimate_43_wrong_sign", "quadftc_pyomo.control.fdi:estimate_stuck_speed_sq",
           Replace("(-1.0) ** i", "(-1.0) ** (i + 1)", "i"),
           (f"{T}::test_estimate_2a_from_healthy",)),
    Mutant("mode_switch_taken_for_2b", "quadftc_pyomo.control.modes:ModeManager.commit",
           Replace("rotor == self.mode.rotor", "rotor != self.mode.rotor"),
           (f"{T}::test_mode_manager_2a_2b_switch_closed_loop",)),
    Mutant("position_kp_kd_swapped", _VACC,
           Replace("ref.acc + self.kp * (ref.pos - x[POS]) + self.kd * (ref.vel - x[VEL])",
                   "ref.acc + self.kd * (ref.pos - x[POS]) + self.kp * (ref.vel - x[VEL])",
                   "self x ref"),
           ("tests/test_position_gains.py",), "the paper's kp = kd hides it"),
    Mutant("sensor_bias_not_added", "quadftc_pyomo.physics.sensors:Sensor._read",
           Replace("v = v + self._bias[name]", "v = v", "self name"),
           ("tests/test_sensors.py::test_each_channel_has_its_std_and_a_constant_bias",)),
    Mutant("exit_check_from_the_origin", "quadftc_pyomo.loop.outcome:exit_check_floats",
           Replace("np.asarray(pos_ref, dtype=float).tolist()",
                   "(0.0 * np.asarray(pos_ref, dtype=float)).tolist()",
                   "v pos_ref"), ("tests/test_exit_check.py",)),
    Mutant("log_torques_from_the_references", "quadftc_pyomo.loop.logs:loop_row",
           Replace("u = params.M @ speeds**2", "u = params.M @ speeds_ref**2",
                   "t x ref_now speeds_ref plant params"), ("tests/test_log_columns.py",)),
    Mutant("fdi_period_closes_at_step_0", "quadftc_pyomo.control.ftc:Schedule.fdi_due",
           Replace("n > 0 and n % self.k_fdi == 0", "n % self.k_fdi == 0", "self n"),
           ("tests/test_ftc.py::test_schedule_runs_each_block_on_its_own_integer_period",)),
    # the realistic preset and the controller's side of docs/rotor_drag.md
    Mutant("held_velocity_with_the_wrong_sign", "quadftc_pyomo.control.nmpc.held:HeldSolver.hold",
           Replace('self._set("vel_hold", v)', 'self._set("vel_hold", -v)', "self vel sq"),
           (f"{R}::test_the_held_velocity_enters_the_prediction_with_its_sign",)),
    Mutant("preset_leaves_the_gyro_range_off",
           "quadftc_pyomo.spec.presets:PresetOrWord.missing",
           Replace("value if found else default", "default", "self c key default ctx"),
           (f"{R}::test_the_realistic_preset_switches_the_terms_and_the_gyro_range_on",)),
    Mutant("fdi_option_ignored", "quadftc_pyomo.control.fdi:FDI.__init__",
           Replace("(FDI_OBSERVER_TERMS if model_terms else FDI_OBSERVER).terms(params)",
                   "FDI_OBSERVER.terms(params)",
                   "self params dt_fdi beta omega0 tau_m model_terms"),
           (f"{R}::test_the_fdi_with_model_terms_does_not_see_the_drag_as_a_fault",)),
)

_PC = "quadftc_pyomo.physics.dynamics:invert_translation"
_THRUST = "quadftc_pyomo.physics.dynamics:thrust_magnitude"
_INV = "quadftc_pyomo.control.position:PositionController.invert"
PLANTED = (
    Mutant("fl_roll_sign", _PC,
           Replace("ops.asin(p.m * (v1 * sps - v2 * cps) / T)",
                   "ops.asin(p.m * (v2 * cps - v1 * sps) / T)", "ops p acc psi"),
           ("tests/test_position.py",)),
    Mutant("fl_pitch_sin_cos_swapped", _PC,
           Replace("ops.atan((v1 * cps + v2 * sps) / az)",
                   "ops.atan((v1 * sps + v2 * cps) / az)", "ops p acc psi"),
           ("tests/test_position.py",)),
    Mutant("fl_feed_forward_dropped", _VACC,
           Replace("ref.acc + self.kp * (ref.pos - x[POS]) + self.kd * (ref.vel - x[VEL])",
                   "self.kp * (ref.pos - x[POS]) + self.kd * (ref.vel - x[VEL])", "self x ref"),
           ("tests/test_position.py",)),
    Mutant("fl_guard_value", _INV,
           Replace("vg[2] = (MIN_VERTICAL_RATIO - 1.0) * g", "vg[2] = -g"),
           ("tests/test_position.py",)),
    Mutant("fl_thrust_without_mass", _THRUST,
           Replace("p.m * ops.sqrt(v1 * v1 + v2 * v2 + az * az)",
                   "ops.sqrt(v1 * v1 + v2 * v2 + az * az)", "ops p acc"),
           ("tests/test_position.py",)),
    Mutant("fl_pitch_not_limited", _INV,
           Replace("theta_l = min(max(theta, -self.eps_max), self.eps_max)", "theta_l = theta"),
           ("tests/test_position.py",)),
    Mutant("lag_decay_inverted", "quadftc_pyomo.physics.rotor_model:decay",
           Replace("math.exp(-h / tau_m)", "math.exp(-tau_m / h)", "h tau_m"),
           ("tests/test_real_motors.py",)),
    Mutant("lag_mean_weight_inverted", "quadftc_pyomo.physics.rotor_model:mean_weight",
           Replace("tau_m / h * (1.0 - math.exp(-h / tau_m))",
                   "h / tau_m * (1.0 - math.exp(-h / tau_m))", "h tau_m"),
           ("tests/test_real_motors.py",)),
    Mutant("step_velocity_without_1_over_T", "quadftc_pyomo.control.trajectory:Trajectory.__call__",
           Replace("vel[st.axis] += st.D * ds / st.T", "vel[st.axis] += st.D * ds"),
           ("tests/test_trajectory.py",)),
    Mutant("step_acceleration_over_T", "quadftc_pyomo.control.trajectory:Trajectory.__call__",
           Replace("acc[st.axis] += st.D * dds / st.T ** 2", "acc[st.axis] += st.D * dds / st.T"),
           ("tests/test_trajectory.py",)),
    Mutant("waypoint_velocity_without_1_over_h",
           "quadftc_pyomo.control.trajectory:Waypoints.__call__",
           Replace("dw @ basis / h", "dw @ basis"), ("tests/test_trajectory.py",)),
    Mutant("circle_velocity_sign", "quadftc_pyomo.control.trajectory:circle_shape",
           Replace("((c, s), (-s, c), (-c, -s))", "((c, s), (s, -c), (-c, -s))", "radius"),
           ("tests/test_trajectory.py",)),
    Mutant("fault_injected_one_step_late", "quadftc_pyomo.loop.simulation:ClosedLoop.inject_faults",
           Replace("self._faults[0].t <= t + 1e-09", "self._faults[0].t <= t - self.dt + 1e-09",
                   "self t"), (S,)),
    Mutant("nmpc_prediction_drops_the_vehicles_terms", _DYN,
           Replace('(HEALTHY_NMPC if m.kind == "healthy" else FAULT_NMPC).terms(params)', "()",
                   "m params dt tau"),
           (f"{PS}::test_the_solved_nmpcs_counter_the_torque",)),
    Mutant("feasibility_adds_the_terms_torque", "quadftc_pyomo.studies.feasibility:_less_terms",
           Replace("tau - np.column_stack(np.broadcast_arrays(*extra))",
                   "tau + np.column_stack(np.broadcast_arrays(*extra))", "params"),
           (f"{PS}::test_the_feasibility_demand_leaves_the_torque_to_the_term",)),
    Mutant("logged_alpha_over_omega_max_sq", "quadftc_pyomo.loop.logs:loop_row",
           Replace("plant.stuck_speed / params.Omega_max",
                   "plant.stuck_speed / params.Omega_max_sq",
                   "t x ref_now speeds_ref plant params"),
           ("tests/test_log_columns.py",)),
)

SWAP = (
    Mutant("table_1_rotors_2_4_swapped", "quadftc_pyomo.control.fdi:isolate",
           Replace("4 if same else 2", "2 if same else 4"), (f"{T}::test_table_1_isolation",)),
    Mutant("nmpc_gyroscopic_at_the_angles", _DYN,
           Replace("rotation(params, omega, torque)", "rotation(params, eta, torque)",
                   "m params dt tau"), (A,)),
    Mutant("M_yaw_row_signs", _MIXER,
           Replace("b * (s2 + s4 - s1 - s3)", "b * (s1 + s3 - s2 - s4)", "p sq"), (A,)),
    Mutant("M_roll_pitch_rows_swapped", _MIXER,
           Replace("(kt * (s1 + s2 + s3 + s4), lkt * (s4 - s2), lkt * (s3 - s1),"
                   " b * (s2 + s4 - s1 - s3))",
                   "(kt * (s1 + s2 + s3 + s4), lkt * (s3 - s1), lkt * (s4 - s2),"
                   " b * (s2 + s4 - s1 - s3))", "p sq"),
           (A,)),
    Mutant("stuck_share_added_in_23", "quadftc_pyomo.control.allocation:fault_speeds_sq",
           Replace("u_hat - fa.M_hat_i * Omega_alpha_sq", "u_hat + fa.M_hat_i * Omega_alpha_sq",
                   "fa T tau2 Omega_alpha_sq"), (A,)),
    Mutant("yaw_26_without_factor_4", "quadftc_pyomo.control.nmpc.model:_declare_yaw_prediction",
           Replace("4.0 * fa.M4_i / ts[2]", "fa.M4_i / ts[2]", "m fa ts"), (A,)),
    Mutant("sample_at_t_applied_taken_as_fresh", "quadftc_pyomo.control.modes:ModeManager.observe",
           Replace("out.t <= self._t_applied", "out.t < self._t_applied", "self out"), (T,)),
)

MUTANTS = SURVIVOR + CURATED + PLANTED + SWAP
