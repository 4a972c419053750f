# Where does the paper's FTC work? Every rotor stuck at every value, at three
# moments of the flight, against both baselines (docs/campaign.md).
# 4 rotors x 21 stuck values x 3 fault times x 3 baselines = 756 cases.
name: stuck_grid
description: >-
  Rotor 1-4 stuck at alpha = 0.00..1.00 (step 0.05) at 1.1 s, 2.5 s or 3.6 s of the paper
  trajectory; the paper's FTC, no FTC (FDI observes only) and the oracle (fault known at onset).
base:
  name: stuck_grid
  duration: 5.1               # [s] replaced per case: fault time + duration_after_fault
  trajectory: {kind: paper}   # docs/trajectory.md: x, y moving until 2.2 s, z until 3.4 s
# Each case ends 1.5 s after its fault: a fixed window, chosen to keep `make campaign`
# short, with no settle rule. A verdict here holds for that window only: on the paper's
# drag-free plant the yaw spin keeps growing after it (rotor 1 stuck at 0 at 2.5 s reaches
# 384 rad/s within the window, and runs continued past it lose control), so "control kept"
# in this store does not mean the flight stays flyable. The settled verdicts, on the
# paper's plant and on the realistic preset, are campaigns/stuck_grid_plants.yaml's
# (docs/campaign.md, "Windows that settle").
duration_after_fault: 1.5
timeout_s: 300                # [s] a case that hangs is stopped and recorded as failed
axes:
  rotor: [1, 2, 3, 4]
  alpha: {start: 0.0, stop: 1.0, step: 0.05}
  fault_time:
    - 1.1   # during the manoeuvre: x and y at their largest speed (x step mid-point at 1.1 s)
    - 2.5   # the paper's fault time: z decelerating hardest (peak at 2.46 s), docs/trajectory.md
    - 3.6   # at rest: every step of the trajectory has ended (z at 3.4 s): hover demand only
  baseline: [paper, no_ftc, oracle]
