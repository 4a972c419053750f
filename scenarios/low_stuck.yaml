# A stuck value well below hover (alpha_hover = 0.67, docs/decisions.md D1):
# rotor 1 stuck at alpha = 0.6 from 2.0 s. Rotor 3 must drop to about 0.6 for
# pitch, rotors 2 and 4 rise to about 0.73 to keep the thrust: still inside
# [0, Omega_max]. Not in the paper (which shows 0.66 and 0.68); our choice.
# Omitted keys take their defaults (Table 2, Sec. 4; docs/scenario.md).
name: low_stuck
description: Rotor 1 stuck at alpha = 0.6 (below hover) from 2.0 s to the end at 4 s.
duration: 4.0                 # [s]

trajectory: {kind: paper}

faults:
  - {t: 2.0, rotor: 1, alpha: 0.6}
