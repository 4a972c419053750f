"""One-line reasons for the mutants of ``make mutants`` that are not killed.

Keys are mutmut 3 mutant names. A reason is the argument that the mutant is
equivalent ("equivalent:": no input of the documented domain, numbers, tells it from
the original; the dtype mutants differ on strings or objects, which no API takes), or
why it is left alive, or for a timeout the test that kills it alone;
results/mutation.md prints it next to the mutant.
"""

_CC = "quadftc_pyomo.control.allocation.x_chebyshev_centre__mutmut_"

_RK4 = "quadftc_pyomo.physics.plant.x__rk4_stages__mutmut_"
_ZIP = ("equivalent: zip's strict=True only adds a length check, and x and every stage "
        "derivative of _rhs always have the 12 state entries")
_CTRL = "quadftc_pyomo.control.nmpc.controller.xǁAttitudeControllerǁ"
_RESET = ("equivalent: reset() also resets every solver, so the next solve starts cold "
          "whatever starts_cold() makes of the forgotten key and status")
_MODEL = "quadftc_pyomo.control.nmpc.model.x_"
_FTC = "quadftc_pyomo.control.ftc.xǁFaultTolerantControllerǁ"
_TOL = ("left alive (not equivalent): differs only when the tested quantity equals the "
        "tolerance exactly, a float coincidence; a test would pin the tolerance's own end")
_HOLD = ("left alive (not equivalent): without the speed, hold() marks the rotor and the next "
         "advance() sets its predicted speed to its reference, the same estimate (24); only "
         "the lagged torque the NMPC starts from at the switching step differs")
_U_HAT = ("equivalent: u_hat is only multiplied by float matrices (M_hat_not_i_inv, yaw_gain), "
          "so its dtype never shows")

_TIMEOUT = ("timeout (counted caught): the selected tests ran past their CPU limit; run "
            "alone with MUTANT_UNDER_TEST, tests/test_allocation.py kills it in under 20 s")

NOTES: dict[str, str] = {
    "quadftc_pyomo.control.allocation.x_fault_feasible_set__mutmut_4": _TIMEOUT,
    "quadftc_pyomo.control.fdi.x__vec__mutmut_13": (
        "equivalent: numpy (2.4 here) reads a negative size in reshape as 'infer it', "
        "-2 as -1"),
    **{_RK4 + str(k): _ZIP for k in (16, 19, 20, 29, 32, 33, 42, 45, 46, 62, 68, 69)},
    "quadftc_pyomo.physics.plant.xǁPlantǁ__init____mutmut_5": (
        "equivalent: x0 is read only entry by entry through float(), after the shape check"),
    "quadftc_pyomo.physics.plant.xǁPlantǁ__init____mutmut_7": "equivalent: as __init___5",
    "quadftc_pyomo.control.allocation.x_fault_speeds_sq__mutmut_3": _U_HAT,
    "quadftc_pyomo.control.allocation.x_fault_speeds_sq__mutmut_5": _U_HAT,
    "quadftc_pyomo.control.allocation.x_uncontrolled_yaw_torque__mutmut_3": _U_HAT,
    "quadftc_pyomo.control.allocation.x_uncontrolled_yaw_torque__mutmut_5": _U_HAT,
    "quadftc_pyomo.control.allocation.x_retract__mutmut_3": (
        "equivalent: x only enters d = x - centre and centre + lam d, with lam a float"),
    "quadftc_pyomo.control.allocation.x_retract__mutmut_5": "equivalent: as retract_3",
    "quadftc_pyomo.control.fdi.x_isolate__mutmut_4": (
        "equivalent: d is only read through abs, max, <=, sign and isfinite, which agree on "
        "integer and float entries of the same value"),
    "quadftc_pyomo.control.fdi.x_isolate__mutmut_6": "equivalent: as isolate_4",
    "quadftc_pyomo.control.fdi.x_estimate_stuck_speed_sq__mutmut_11": (
        "equivalent: the entry d[2] is converted by float() at once"),
    "quadftc_pyomo.control.fdi.x_estimate_stuck_speed_sq__mutmut_13": "equivalent: as _11",
    **{_CTRL + f"reset__mutmut_{k}": _RESET for k in (4, 5, 6)},
    _CTRL + "fault_step__mutmut_47": (
        "left alive (not equivalent, found by review): roll and pitch share one torque scale, "
        "so scaled and unscaled balls are the same, but where the largest ball is not unique "
        "HiGHS may return another centre of it; the safe torque lies in (25) either way"),
    "quadftc_pyomo.outputs.summary.x_timing_stats__mutmut_3": (
        "equivalent: every statistic goes through float(), and numpy's mean, median, "
        "percentile and max of integers are those of the same values as floats"),
    "quadftc_pyomo.outputs.summary.x_timing_stats__mutmut_5": "equivalent: as timing_stats_3",
    "quadftc_pyomo.outputs.summary.x__nmpc_block__mutmut_9": (
        "equivalent: the sum of an empty column is 0, the value of the else branch"),
    "quadftc_pyomo.outputs.summary.x__match_faults__mutmut_83": (
        "left alive (not equivalent): < and <= differ only for a sample stamped exactly "
        "t + 0.02 s + 1e-9 s, the far end of the rounding guard of the window (t, t + 0.02 s]; "
        "a test would pin the guard's own end, not the window"),
    "quadftc_pyomo.outputs.summary.x__fdi_block__mutmut_3": (
        "equivalent: the FDI log of a run always has its columns (logs.fdi_frame), and an "
        "empty one then gives an empty mask, so the peak is None either way"),
    "quadftc_pyomo.control.fdi.x__vec__mutmut_4": (
        "equivalent: an integer array of the right shape then skips the float conversion, "
        "and the FDI uses it only in float arithmetic (observer, residual)"),
    "quadftc_pyomo.control.fdi.xǁFDIǁupdate__mutmut_28": _TOL,
    "quadftc_pyomo.control.ftc.x_steps_per__mutmut_11": _TOL,
    _FTC + "_check_time__mutmut_6": _TOL,
    _FTC + "__init____mutmut_33": (
        "left alive (not equivalent): rotor 2's fault model is then built at its first fault "
        "step, not at construction; the commands are the same, the time of that step and the "
        "cache's contents after construction differ"),
    _FTC + "__init____mutmut_73": (
        "equivalent: _ref is set at step 0 (the position loop runs at n = 0) before anything "
        "reads it"),
    _FTC + "__init____mutmut_74": "equivalent: as __init___73, for _pos_cmd",
    _FTC + "_predicted_torques__mutmut_3": _HOLD,
    _FTC + "_predicted_torques__mutmut_5": _HOLD,
    _CTRL + "__init____mutmut_18": (
        "equivalent: the first solve of a controller starts cold whatever the initial key "
        "and status (starts_cold: no previous key of this model), and cache.claim() resets a "
        "solver that another controller used"),
    _CTRL + "__init____mutmut_19": "equivalent: as __init___18",
    _CTRL + "__init____mutmut_20": "equivalent: as __init___18",
    _CTRL + "_solver__mutmut_1": (
        "left alive (not equivalent): asking the process cache every time returns the same "
        "solver object, until more than cache.MAX_ENTRIES (48) solvers were built in the "
        "process and this one was evicted; then a new, cold one"),
    _CTRL + "_solver__mutmut_2": "left alive (not equivalent): as _solver_1",
    _CTRL + "_run__mutmut_1": (
        "equivalent: the default Omega_alpha_sq is used only by healthy solves, whose model "
        "has no such Param (solvers._prepare skips it; rollout_guess reads it for faults)"),
    **{_CTRL + f"_run__mutmut_{k}": (
        "equivalent: eta, omega and the references go into the solver's float parameter "
        "vector (solvers._prepare) and through isfinite/abs, which agree on integers")
       for k in (18, 20, 23, 25, 28, 30)},
    _CTRL + "healthy_step__mutmut_34": (
        "left alive (not equivalent): the healthy safe command reaches the Chebyshev branch "
        "only when zero torque is within ZERO_MARGIN of a face of (20), i.e. T_r within "
        "1e-6 T_max of 0 or T_max, where the set is a box 1e-6 of the torque range wide "
        "around zero: scaled or not, the centre lies in it"),
    "quadftc_pyomo.control.allocation.x_healthy_speeds_sq__mutmut_4": (
        "equivalent: u only enters M_inv @ u, a float product whatever u's dtype"),
    "quadftc_pyomo.control.allocation.x_healthy_speeds_sq__mutmut_6": (
        "equivalent: as healthy_speeds_sq_4"),
    "quadftc_pyomo.control.allocation.x_speeds_from_sq__mutmut_9": (
        "equivalent: clip to float bounds and sqrt give floats from integer input too"),
    "quadftc_pyomo.control.allocation.x_speeds_from_sq__mutmut_11": (
        "equivalent: as speeds_from_sq_9"),
    "quadftc_pyomo.control.allocation.x_chebyshev_centre__mutmut_39": (
        "equivalent: linprog's default method is 'highs' since scipy 1.9; pyproject needs >= 1.10"),
    _MODEL + "rollout_guess__mutmut_18": (
        "equivalent: the guess is written into the solver's float start vector"),
    _MODEL + "rollout_guess__mutmut_20": "equivalent: as rollout_guess_18",
    _MODEL + "rollout_guess__mutmut_101": _TOL,
    _MODEL + "_declare_objective__mutmut_13": "equivalent: range(0, N) and range(N) are equal",
    _MODEL + "_declare_objective__mutmut_50": (
        "equivalent: Pyomo's default objective sense is minimize"),
    _CC + "9": "equivalent: for numeric input (the documented one) np.asarray of floats is float",
    _CC + "11": "equivalent: as _9, the dtype argument removed",
    _CC + "28": "equivalent: maximising 2 r instead of r has the same maximiser (the LP's x, r)",
    _CC + "52": "equivalent: scipy's linprog lower-cases the method name",
    _CC + "46": ("equivalent: for numeric input, c divided by the float row norms is float "
                 "whatever its dtype"),
    _CC + "48": "equivalent: as _46, the dtype argument removed",
}
