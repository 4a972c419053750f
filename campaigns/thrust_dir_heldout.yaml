# Held-out alpha grid for the thrust-direction fault controller. RUN ONLY AFTER
# ITS PARAMETERS ARE FROZEN: these stuck values are the midpoints of the 0.05 grid
# (0.025, 0.075, ..., 0.975), none of which stuck_grid_plants or thrust_dir_grid flies.
# Realistic plant only; the paper's FTC against the new one (their oracle variants are
# left out: they score the FDI, not the held-out generalisation).
# The family flights of docs/claims.md are campaigns/thrust_dir_heldout_family.yaml (a
# campaign is one product of axes, and the family is a trajectory axis with the paper's
# two fault events, not this alpha x fault-time grid).
# 4 rotors x 20 stuck values x 3 fault times x 2 baselines = 480 cases.
name: thrust_dir_heldout
description: >-
  Held-out set: rotor 1-4 stuck at alpha = 0.025..0.975 (step 0.05, off the 0.05 grid) at
  1.1 s, 2.5 s or 3.6 s of the paper trajectory; the paper's FTC and the thrust-direction FTC
  on the realistic preset; each case runs until its verdict settles (at most 8 s after the fault).
base:
  name: thrust_dir_heldout
  duration: 5.1               # [s] replaced per case: fault time + settle.max_after_fault_s
  trajectory: {kind: paper}
  controller: {solver: sqp}   # both baselines on the SQP path (the new FTC's 500 Hz fault mode)
duration_after_fault: 1.5     # [s] as stuck_grid_plants
settle:
  tol: 0.02
  over_s: 1.0
  max_after_fault_s: 8.0
timeout_s: 900
axes:                         # outermost first; the pair of baselines innermost, so a store
  plant:                      # cut short holds whole pairs
    realistic: {vehicle.physics: realistic}   # a one-value axis: the rows carry case.plant
  rotor: [1, 2, 3, 4]
  alpha: {start: 0.025, stop: 0.975, step: 0.05}
  fault_time: [1.1, 2.5, 3.6]
  baseline: [paper, thrust_dir]
