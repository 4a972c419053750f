"""The curated mutants: plausible bugs that the fast tier must kill, by behaviour.

Each names its target by import path and its change as a piece of Python
(:mod:`tests.support.planting`); ``tests`` are the fast-tier tests that must fail with
it planted, in this process. ``group`` says where it comes from: ``survivor`` (a
survivor class of mutmut's measurement), ``curated`` (a plausible bug of the same
blocks), ``planted`` (a bug planted by hand in a module mutmut did not cover),
``swap`` (a slip mutmut does not make: swapped rows, signs, arguments) and ``hand``
(planted by hand: arguments swapped, a wrong axis or frame, an off-by-one in a schedule,
a resume key that drops a field, and bugs in modules mutmut does not cover, this round's
physics source, seam, terms, settle rule and campaign checks among them).
No test of ``tests/test_reproduce.py`` (the committed-results regression) may be a
killer: it would accept the bug after the next ``make reproduce``.
"""

from __future__ import annotations

from .planting import Mutant, Replace, SwapArgs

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
           "quadftc_pyomo.spec.presets:_FromPreset.missing",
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

# "planted by hand": bugs of the kinds mutmut does not make (arguments swapped, a
# wrong axis or frame, an off-by-one in a schedule, a frame flipped in one consumer of the
# physics source, a resume key that drops a field) and bugs in modules it does not cover,
# this round's code among them (physics source, consumers, tracer, rotor drag, settle,
# controller seam, preset, gyro range, campaign checks)
_RD = "quadftc_pyomo.physics.rotor_drag"
_SETTLE = "quadftc_pyomo.loop.settle"
_CHECKS = "quadftc_pyomo.studies.campaign.checks"
_METRICS = "quadftc_pyomo.studies.campaign.metrics"
_CANON = "quadftc_pyomo.studies.campaign.canonical"
H = "tests/test_case_hash.py"
M = "tests/test_campaign_metrics.py"
SC = "tests/test_settle_campaign.py"
ST = "tests/test_settle.py"
RD = "tests/test_rotor_drag.py"
HAND = (
    # this round's code
    Mutant("euler_rates_pitch_row_sign", "quadftc_pyomo.physics.dynamics:euler_rates",
           Replace("cph * wy - sph * wz", "cph * wy + sph * wz", "ops eta omega"),
           (f"{PS}::test_translation_euler_rates_and_rotation_are_the_papers_matrix_forms",)),
    Mutant("added_force_not_over_mass", "quadftc_pyomo.physics.dynamics:translation",
           Replace("ai + fi * (1.0 / p.m)", "ai + fi", "ops p eta T force"), (PS,)),
    Mutant("consumer_drops_a_term_whose_force_it_skips",
           "quadftc_pyomo.physics.consumers:Consumer.why_not",
           Replace("all(self.wrench[w] for w in given)", "any(self.wrench[w] for w in given)",
                   "self term"),
           (f"{R}::test_the_fault_nmpc_with_model_terms_predicts_the_spin_decaying",)),
    Mutant("drag_velocity_rotated_body_to_world", f"{_RD}:_body_velocity",
           Replace("_matTvec(rows, ctx.vel)", "_matvec(rows, ctx.vel)", "ops ctx"),
           (f"{RD}::test_a_pure_translation_gives_a_force_opposing_the_in_plane_velocity",)),
    Mutant("inflow_roll_rate_on_rotors_2_4_swapped", f"{_RD}:InducedInflow._axial",
           Replace("(k * o1 * (vz - by), k * o2 * (vz - bx), k * o3 * (vz + by),"
                   " k * o4 * (vz + bx))",
                   "(k * o1 * (vz - by), k * o2 * (vz + bx), k * o3 * (vz + by),"
                   " k * o4 * (vz - bx))", "self ops p ctx"),
           (f"{RD}::test_a_climb_loses_thrust_and_a_roll_rate_is_damped",)),
    Mutant("rotor_gyro_h_cross_omega", f"{_RD}:RotorGyro.torque",
           Replace("(-wy * h, wx * h, 0.0 * h)", "(wy * h, -wx * h, 0.0 * h)", "self ops p ctx"),
           (f"{RD}::test_rotor_gyro_torque_is_minus_omega_cross_the_rotor_momentum",)),
    Mutant("tracer_writes_a_reflected_division_backwards",
           "quadftc_pyomo.physics.fastpath:_Sym.__rtruediv__",
           Replace('self._op(o, "/", self)', 'self._op(self, "/", o)', "self o"),
           ("tests/test_fastpath.py::test_plant_fast_path_agrees_with_python",),
           "1.0 / p.m: the generated step must equal the Python source"),
    Mutant("fdi_codegen_adds_the_terms_torque", "quadftc_pyomo.physics.fastpath:fdi_source",
           Replace("tau_p = [a - b for a, b in zip(tau_p, extra, strict=True)]",
                   "tau_p = [a + b for a, b in zip(tau_p, extra, strict=True)]", "params terms"),
           ("tests/test_fastpath.py::test_fdi_fast_path_agrees_with_python",)),
    Mutant("settle_first_check_before_two_windows", f"{_SETTLE}:SettleMonitor.__init__",
           Replace("self.t_first = self.t_fault + max(float(after_fault_s), 2.0 * self.over_s)",
                   "self.t_first = self.t_fault + float(after_fault_s)",
                   "self tol over_s t_fault after_fault_s"),
           (f"{ST}::test_the_checks_start_two_windows_after_the_fault_when_after_fault_s_is_shorter",)),
    Mutant("settle_previous_window_one_window_early", f"{_SETTLE}:window_means",
           Replace("t_now - 2.0 * over_s", "t_now - 3.0 * over_s", "t v t_now over_s"),
           (f"{ST}::test_a_signal_that_settles_settles_once_two_windows_agree",)),
    Mutant("settled_yaw_rate_over_the_whole_run", f"{_SETTLE}:SettleMonitor.yaw_rate",
           Replace("keep = t > t[-1] - self.over_s + _EPS", "keep = t > t[0] - _EPS", "self"),
           (f"{ST}::test_the_settled_yaw_rate_is_the_mean_over_the_last_window_only",)),
    Mutant("oracle_baseline_flies_the_papers_fdi", "quadftc_pyomo.control.registry:_paper",
           Replace("scenario = replace(scenario, fdi=replace(scenario.fdi, mode=fdi_mode))",
                   "pass", "scenario params omega0 trajectory fdi_mode"),
           ("tests/test_controller_seam.py::test_named_configurations_fly_what_their_fdi_mode_flew",)),
    Mutant("protocol_members_and_methods_swapped", "quadftc_pyomo.control.protocol:missing_members",
           Replace("METHODS if methods_only else MEMBERS", "MEMBERS if methods_only else METHODS",
                   "obj methods_only"),
           ("tests/test_controller_seam.py::test_the_template_flies_through_run",)),
    Mutant("gyro_range_checked_on_the_positive_side_only",
           "quadftc_pyomo.physics.sensors:Sensor._gyro",
           Replace("np.any(np.abs(v) > r)", "np.any(v > r)", "self x"),
           (f"{ST}::test_the_log_says_when_the_gyro_clipped",)),
    Mutant("recheck_passes_a_half_step_without_rms", f"{_CHECKS}:Recheck.ok",
           Replace("ch is not None and ch <= RMS_TOL", "ch is None or ch <= RMS_TOL", "self"),
           (f"{SC}::test_a_recheck_fails_on_a_changed_verdict_or_an_rms_beyond_1_percent",)),
    Mutant("recheck_picks_the_least_spin", f"{_CHECKS}:worst_spin",
           Replace('rows[ok].assign(_s=spin[ok]).sort_values("_s", ascending=False)["hash"]'
                   '.head(n).tolist()',
                   'rows[ok].assign(_s=spin[ok]).sort_values("_s", ascending=True)["hash"]'
                   '.head(n).tolist()', "rows n"),
           (f"{SC}::test_the_worst_spin_rows_are_the_fastest_spinning_ones_that_ran",)),
    Mutant("fdi_terms_given_the_velocity_as_the_angles",
           "quadftc_pyomo.control.ftc:FaultTolerantController._fdi_sample",
           Replace("self.fdi.sample(meas.t, rates, mean_sq, rate_sq, self._eta_read,"
                   " self._vel_read)",
                   "self.fdi.sample(meas.t, rates, mean_sq, rate_sq, self._vel_read,"
                   " self._eta_read)", "self meas own"),
           (f"{R}::test_model_terms_take_the_angles_and_velocity_the_sensor_read_not_the_true_"
            "state",)),
    Mutant("inflow_force_along_the_third_row", f"{_RD}:InducedInflow.force",
           Replace("(rows[0][2] * fz, rows[1][2] * fz, rows[2][2] * fz)",
                   "(rows[2][0] * fz, rows[2][1] * fz, rows[2][2] * fz)", "self ops p ctx"),
           (f"{RD}::test_the_terms_equal_the_rotor_by_rotor_sums_at_random_states",),
           "R^T e_z for the thrust axis R e_z: equal when level"),
    Mutant("plant_terms_at_the_position", "quadftc_pyomo.physics.dynamics:rhs",
           Replace("Context(eta=eta, omega=omega, vel=x[3:6], sq_speeds=sq_speeds)",
                   "Context(eta=eta, omega=omega, vel=x[0:3], sq_speeds=sq_speeds)",
                   "ops p x wrench terms sq_speeds"),
           (f"{RD}::test_the_plants_drag_follows_its_velocity_and_not_where_it_is",)),
    Mutant("settle_drops_the_sample_at_the_fault", f"{_SETTLE}:SettleMonitor.observe",
           Replace("t < self.t_fault - _EPS", "t <= self.t_fault + _EPS", "self t"),
           (f"{ST}::test_the_checks_start_two_windows_after_the_fault_when_after_fault_s_is_shorter",)),
    # older modules mutmut does not cover
    Mutant("sensor_bias_added_into_the_state_on_every_read",
           "quadftc_pyomo.physics.sensors:Sensor._read",
           Replace("v = v + self._bias[name]", "v += self._bias[name]", "self name x"),
           ("tests/test_sensors.py::test_each_channel_has_its_std_and_a_constant_bias",),
           "v is a view of the state: the bias builds up in it on every read"),
    Mutant("rms_after_fault_over_the_whole_run", f"{_METRICS}:_after_fault",
           Replace("after, err, tilt = _after(log, t_fault)", "after, err, tilt = _after(log, 0.0)",
                   "log t_fault"),
           (f"{M}::test_rms_and_tilt_after_the_fault_leave_out_what_came_before",)),
    Mutant("loss_of_control_looked_for_from_the_start", f"{_METRICS}:loss_of_control",
           Replace("after, err, tilt = _after(log, t_fault)", "after, err, tilt = _after(log, 0.0)",
                   "log t_fault diverged"),
           (f"{M}::test_loss_of_control_is_looked_for_from_the_fault_on",)),
    Mutant("case_key_drops_a_list_item_field_off_its_default", f"{_CANON}:_prune_items",
           Replace("not (k in defaults and _plain(v) == _plain(defaults[k]))", "not k in defaults",
                   "body"),
           (f"{H}::test_a_field_added_to_list_items_with_its_default_keeps_every_hash",)),
    Mutant("case_key_drops_the_duration", f"{_CANON}:canonical",
           Replace('out["duration"] = resolved["duration"]', "pass", "resolved"),
           (f"{H}::test_a_value_off_its_default_changes_the_hash",)),
    Mutant("rehash_key_drops_the_label_values", "quadftc_pyomo.studies.campaign.rehash:label_key",
           Replace("json.dumps(labels, sort_keys=True)", "json.dumps(sorted(labels))", "labels"),
           (f"{H}::test_rehash_matches_rows_by_their_labels_and_keeps_the_rest",)),
    Mutant("position_loop_yaw_read_from_roll",
           "quadftc_pyomo.control.position:PositionController.__call__",
           Replace("float(x[8])", "float(x[6])", "self x ref"),
           ("tests/test_position.py::test_controller_without_active_limit_commands_v",)),
    Mutant("predictor_holds_the_next_rotor",
           "quadftc_pyomo.physics.rotor_model:RotorPredictor.hold",
           Replace("self._speeds[rotor - 1] = min(max(float(speed), 0.0), self.Omega_max)",
                   "self._speeds[rotor % 4] = min(max(float(speed), 0.0), self.Omega_max)",
                   "self rotor speed"),
           ("tests/test_real_motors.py::test_hold_sets_the_named_rotor_at_once_and_only_it",)),
    Mutant("lag_solver_eta_and_eta_ref_swapped", "quadftc_pyomo.control.nmpc.lag:LagSolver.solve",
           Replace("self.inner.solve(eta, omega, eta_ref, T_r, u_prev, Omega_alpha_sq)",
                   "self.inner.solve(eta_ref, omega, eta, T_r, u_prev, Omega_alpha_sq)",
                   "self eta omega eta_ref T_r u_prev Omega_alpha_sq u_act0"),
           ("tests/test_real_motors.py::test_the_lag_solver_turns_towards_the_reference_from_the_"
            "actual_torques_it_is_given",)),
    Mutant("rti_one_iteration_taken_as_failed", "quadftc_pyomo.control.nmpc.sqp:RtiSolver._judge",
           Replace('status == "Maximum_Iterations_Exceeded"', 'status == "Solve_Succeeded"',
                   "self stats warm"),
           ("tests/test_nmpc_sqp.py::test_rti_warm_step_is_one_iteration_and_feasible",)),
    Mutant("waypoint_pieces_drop_the_last_leg", "quadftc_pyomo.control.trajectory:Waypoints.pieces",
           Replace("range(len(ts) - 1)", "range(len(ts) - 2)", "self"),
           ("tests/test_feasibility_pieces.py::test_a_last_waypoint_leg_of_8_ms_is_refused_too",),
           "the feasibility grid samples each piece: the last leg went unchecked"),
    Mutant("feasibility_body_rate_q_sign", "quadftc_pyomo.studies.feasibility:_body_rates",
           Replace("cf * dth + sf * ct * dpsi", "cf * dth - sf * ct * dpsi", "eta deta ddeta"),
           ("tests/test_feasibility_pieces.py::test_the_body_rates_of_the_demand_invert_the_euler_"
            "rates_of_the_physics_source",)),
    Mutant("preset_not_read_after_the_vehicle_section", "quadftc_pyomo.spec.presets:_preset",
           Replace('getattr(vehicle, "physics", "paper")', '"paper"', "ctx"),
           (f"{R}::test_the_realistic_preset_switches_the_terms_and_the_gyro_range_on",)),
    Mutant("position_loop_at_the_end_of_its_period",
           "quadftc_pyomo.control.ftc:Schedule.position_due",
           Replace("n % self.k_position == 0", "(n + 1) % self.k_position == 0", "self n"),
           ("tests/test_ftc.py::test_schedule_runs_each_block_on_its_own_integer_period",)),
    # arguments swapped (SwapArgs: the caller's values land in each other's parameters)
    Mutant("settle_change_relative_to_the_earlier_window", f"{_SETTLE}:_changed", SwapArgs(0, 1),
           (f"{ST}::test_the_change_is_relative_to_the_last_windows_mean",)),
    Mutant("mean_sq_speeds_speeds_and_target_swapped",
           "quadftc_pyomo.physics.rotor_model:mean_sq_speeds", SwapArgs(0, 1),
           ("tests/test_real_motors.py::test_exact_lag_and_mean_square_match_fine_integration",)),
    Mutant("observer_rates_and_accelerations_swapped",
           "quadftc_pyomo.physics.dynamics:torque_from_rates", SwapArgs(1, 2),
           ("tests/test_fdi.py::test_observer_exact_without_gyroscopic_term",)),
    Mutant("exit_check_y_and_z_swapped", "quadftc_pyomo.loop.outcome:exit_check_floats",
           Replace("(p[0] - rx, p[1] - ry, p[2] - rz)", "(p[0] - rx, p[1] - rz, p[2] - ry)",
                   "v pos_ref"), ("tests/test_exit_check.py",)),
    Mutant("degraded_at_exactly_the_limit", "quadftc_pyomo.loop.outcome:grade",
           Replace("share > MAX_FALLBACK_SHARE", "share >= MAX_FALLBACK_SHARE", "fallbacks norm_d"),
           ("tests/test_run_integrity.py::test_grade_marks_runs_that_fell_back_or_lost_the_residual",)),
)

MUTANTS = SURVIVOR + CURATED + PLANTED + SWAP + HAND
