# Proving flight of the thrust-direction controller: rotor 3 stuck at alpha 0.2 from 2.5 s on the realistic preset,
# paper trajectory, fault + 4 s (docs/thrust_direction.md). The controller is the paper's;
# `controller.kind: thrust_dir` flies the thrust-direction fault controller.
name: thrust_dir_r3a02
description: >-
  Rotor 3 stuck at 0.2 Omega_max from 2.5 s on the realistic preset (docs/thrust_direction.md).
duration: 6.5
vehicle:
  physics: realistic
trajectory: {kind: paper}
faults:
  - {t: 2.5, rotor: 3, alpha: 0.2}
