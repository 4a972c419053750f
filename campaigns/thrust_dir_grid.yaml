# The thrust-direction fault controller on stuck_grid_plants' cases: the same
# base, settle rule, axes and plants, only the baselines are the new controller and its
# oracle variant. The paper / oracle / no_ftc rows of the same cases are in the
# stuck_grid_plants store; quadftc_pyomo/studies/thrust_dir.py matches them by
# (plant, rotor, alpha, t_fault) (docs/thrust_direction_eval.md).
# 4 rotors x 21 stuck values x 3 fault times x 2 baselines x 2 plants = 1008 cases.
name: thrust_dir_grid
description: >-
  Rotor 1-4 stuck at alpha = 0.00..1.00 (step 0.05) at 1.1 s, 2.5 s or 3.6 s of the paper
  trajectory; the thrust-direction FTC and its oracle variant; on the paper's plant and on the
  realistic preset; each case runs until its verdict settles (at most 8 s after the fault).
base:
  name: thrust_dir_grid
  duration: 5.1               # [s] replaced per case: fault time + settle.max_after_fault_s
  trajectory: {kind: paper}   # docs/trajectory.md: x, y moving until 2.2 s, z until 3.4 s
  controller: {solver: sqp}   # the path made for its 500 Hz fault mode (docs/thrust_direction.md);
                              # the paper/oracle/no_ftc rows of stuck_grid_plants are IPOPT's
duration_after_fault: 1.5     # [s] as stuck_grid_plants: the same window rule on both sides
settle:                       # loop/settle.py: as stuck_grid_plants
  tol: 0.02
  over_s: 1.0
  max_after_fault_s: 8.0
timeout_s: 900                # [s] a case that hangs is stopped and recorded as failed
axes:                         # outermost first: the cases run in this order, so a store cut
  plant:                      # short holds whole blocks, the realistic plant's new FTC first
    realistic: {vehicle.physics: realistic}   # rotor drag, induced inflow, rotor gyro, BMI088 range
    paper: {}                             # the paper's model: no drag, exact gyro
  baseline: [thrust_dir, thrust_dir_oracle]
  rotor: [1, 2, 3, 4]
  alpha: {start: 0.0, stop: 1.0, step: 0.05}
  fault_time: [1.1, 2.5, 3.6]
