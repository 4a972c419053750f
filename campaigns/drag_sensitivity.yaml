# The realistic plant's verdicts against each drag coefficient over x0.5 to x2
# (docs/rotor_drag.md, "Sensitivity of the campaign verdicts"): the paper's FTC on the realistic preset,
# each coefficient of physics/rotor_drag.py halved and doubled in turn, the others at
# their values (k_d, k_z after Förster 2015; J_r an estimate). Rotor 1; alpha on a 0.2
# grid plus 0.7 (inside [0.62, 0.71], the stuck values whose r* stays within the gyro's
# range at the preset's coefficients; r* changes sign near 0.67); the fault during the manoeuvre and at rest; each case run until its
# verdict settles. 1 rotor x 7 stuck values x 2 fault times x 7 variants = 98 cases
# (kept small for time: the cases of stuck_grid_plants take 4-5 s each on 2 cores).
name: drag_sensitivity
description: >-
  Rotor 1 stuck at alpha = 0, 0.2, 0.4, 0.6, 0.7, 0.8, 1 at 1.1 s or 3.6 s of the paper
  trajectory, the paper's FTC on the realistic preset, with each of k_d, k_z and J_r
  halved and doubled in turn (variant `base`: the preset's values); each case runs until its
  verdict settles (at most 8 s after the fault). The report's "Verdicts per variant" table
  counts the cases whose verdict differs from `base`.
base:
  name: drag_sensitivity
  duration: 5.1               # [s] replaced per case: fault time + settle.max_after_fault_s
  trajectory: {kind: paper}
  vehicle: {physics: realistic}
duration_after_fault: 1.5
settle: {tol: 0.02, over_s: 1.0, max_after_fault_s: 8.0}
timeout_s: 900
axes:
  rotor: [1]
  alpha: [0.0, 0.2, 0.4, 0.6, 0.7, 0.8, 1.0]
  fault_time: [1.1, 3.6]
  baseline: [paper]
  variant:
    base: {}
    k_d_x0.5: {vehicle.k_d: 5.1253e-7}      # Förster's 10.2506e-7 kg/rad halved
    k_d_x2: {vehicle.k_d: 2.05012e-6}
    k_z_x0.5: {vehicle.k_z: 3.7765e-7}      # Förster's 7.5530e-7 kg/rad halved
    k_z_x2: {vehicle.k_z: 1.5106e-6}
    J_r_x0.5: {vehicle.J_r: 2.5e-8}         # the 5e-8 kg m^2 estimate halved
    J_r_x2: {vehicle.J_r: 1.0e-7}
