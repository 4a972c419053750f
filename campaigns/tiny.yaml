# A tiny campaign for the tests and for a first look (docs/campaign.md):
# 2 rotors x 2 stuck values x 3 baselines = 12 cases of 0.5 s each.
name: tiny
description: Rotors 1 and 4 stuck at 0.55 or 0.75 at 0.3 s, paper trajectory, each baseline.
base:                          # an inline scenario; omitted keys take their defaults
  name: tiny
  duration: 1.0                # [s] replaced per case: fault time + duration_after_fault
  trajectory: {kind: paper}
duration_after_fault: 0.2      # [s] enough for the detection (paper: ~10 ms) and a first response
axes:
  rotor: [1, 4]
  alpha: [0.55, 0.75]
  fault_time: [0.3]            # [s] during the manoeuvre
  baseline: [paper, no_ftc, oracle]
