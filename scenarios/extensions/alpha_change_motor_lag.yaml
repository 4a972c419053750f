# The paper's fault scenario (scenarios/alpha_change.yaml) on motors with a 50 ms
# first-order lag (a Crazyflie-class vehicle), flown by the lag-aware options of
# docs/real_motors.md. Not in the paper: its rotors follow their references at once (7),
# and its scheme as published diverges from about 20 ms of lag.
name: alpha_change_motor_lag
description: >-
  Rotor 4 stuck at its previous speed from 2.5 s, at 0.68 Omega_max from 3 s, with
  tau_m = 50 ms motors; lag-aware NMPC (N_p = 10) and FDI.
duration: 4.0
vehicle:
  tau_m: 0.05                 # [s] the plant's motor time constant
controller:
  rotor_model: lag            # the NMPCs and the FDI carry the lag
  tau_m: vehicle              # the controller assumes the plant's value (try 0.025, 0.075)
  healthy:
    horizon: 10               # N_p = 10: with 5 the lag-aware NMPC diverges at 50 ms
faults:
  - {t: 2.5, rotor: 4, alpha: hold}
  - {t: 3.0, rotor: 4, alpha: 0.68}
