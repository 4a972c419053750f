# The realistic plant's verdicts against each drag coefficient over x0.5 to x2
# (issue 22; docs/rotor_drag.md "Sensitivity"): the paper's FTC on the realistic preset,
# each coefficient of physics/rotor_drag.py halved and doubled in turn, the others at
# their values (k_d, k_z after Förster 2015; J_r an estimate). Rotors 1 and 2 (3 and 4
# mirror them: the same spin direction as 1 and 2 respectively, the arms swapped);
# alpha on a 0.1 grid; the three fault times; each case run until its verdict settles.
# 2 rotors x 11 stuck values x 3 fault times x 7 variants = 462 cases.
name: drag_sensitivity
description: >-
  Rotors 1 and 2 stuck at alpha = 0.0..1.0 (step 0.1) at 1.1 s, 2.5 s or 3.6 s of the paper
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
  rotor: [1, 2]
  alpha: {start: 0.0, stop: 1.0, step: 0.1}
  fault_time: [1.1, 2.5, 3.6]
  baseline: [paper]
  variant:
    base: {}
    k_d_x0.5: {vehicle.k_d: 5.1253e-7}      # Förster's 10.2506e-7 kg/rad halved
    k_d_x2: {vehicle.k_d: 2.05012e-6}
    k_z_x0.5: {vehicle.k_z: 3.7765e-7}      # Förster's 7.5530e-7 kg/rad halved
    k_z_x2: {vehicle.k_z: 1.5106e-6}
    J_r_x0.5: {vehicle.J_r: 2.5e-8}         # the 5e-8 kg m^2 estimate halved
    J_r_x2: {vehicle.J_r: 1.0e-7}
