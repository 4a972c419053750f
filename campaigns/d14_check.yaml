# Cause check for the stuck_grid report: the paper's FTC isolates the right rotor
# at 1.1 s (during the manoeuvre) and still loses control ~1.3 s later, with the
# yaw spinning at 50-200 rad/s. Does the attitude-rate FL inversion (D14,
# docs/decisions.md) keep control? 2 rotors x 3 stuck values x 2 inversions.
name: d14_check
description: Does the attitude-rate FL inversion (D14) keep control where the paper's FTC loses it during the manoeuvre?
base: {name: d14_check, duration: 2.6, trajectory: {kind: paper}}
duration_after_fault: 1.5
axes:
  rotor: [1, 4]
  alpha: [0.25, 0.5, 0.75]
  fault_time: [1.1]
  controller.position.inversion: [position, attitude]
