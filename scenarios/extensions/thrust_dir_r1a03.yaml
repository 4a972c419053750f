# Proving flight of the thrust-direction controller: rotor 1 stuck at alpha 0.3 from 1.1 s on the realistic preset,
# paper trajectory, fault + 4 s (docs/thrust_direction.md). The controller is the paper's;
# `controller.kind: thrust_dir` flies the thrust-direction fault controller.
name: thrust_dir_r1a03
description: >-
  Rotor 1 stuck at 0.3 Omega_max from 1.1 s on the realistic preset (docs/thrust_direction.md).
duration: 5.1
vehicle:
  physics: realistic
trajectory: {kind: paper}
faults:
  - {t: 1.1, rotor: 1, alpha: 0.3}
