# "Changing the actuator under fault" (paper abstract): the stuck rotor changes
# during the run. The paper shows no figure for it; the values are our choice,
# close to hover (alpha_hover = 0.67, docs/decisions.md D1) so that the three
# healthy rotors stay inside [0, Omega_max]:
#   0   - 2.0 s  nominal functioning;
#   2.0 - 3.0 s  rotor 2 stuck at alpha = 0.70 (rotor 4 must match it for roll,
#                rotors 1 and 3 settle near 0.64);
#   3.0 - 4.5 s  rotor 2 recovers, rotor 4 stuck at alpha = 0.66 (at most one
#                rotor stuck at a time, paper Sec. 2).
# Omitted keys take their defaults (Table 2, Sec. 4; docs/scenario.md).
name: rotor_switch
description: Rotor 2 stuck at 0.70 from 2.0 s, then rotor 4 stuck at 0.66 from 3.0 s to 4.5 s.
duration: 4.5                 # [s]

trajectory: {kind: paper}

faults:
  - {t: 2.0, rotor: 2, alpha: 0.70}
  - {t: 3.0, rotor: 4, alpha: 0.66}
