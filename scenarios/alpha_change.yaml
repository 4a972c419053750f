# The fault scenario of the paper, Sec. 4 ("Simulation results"):
#   0   - 2.5 s  nominal functioning;
#   2.5 - 3   s  rotor 4 stuck at its previous rotating speed (reported as alpha_1 = 0.66);
#   3   - 4   s  rotor 4 stuck at alpha_2 = 0.68 (fraction of Omega_max = 22000 rpm, (9)).
# Controller weights and horizons: Table 2. Rates: Sec. 4 (position 10 Hz, attitude 100 Hz).
# Schema and defaults: docs/scenario.md.
name: alpha_change
description: >-
  Paper Sec. 4: rotor 4 stuck at its previous speed (alpha_1 = 0.66) from 2.5 s,
  then at alpha_2 = 0.68 from 3 s to the end at 4 s.
duration: 4.0                 # [s] paper Sec. 4, Fig. 3-7 end at 4 s

rates:
  plant_hz: 1000              # [Hz] RK4 plant step, docs/decisions.md (paper: not given)
  attitude_hz: 100            # [Hz] paper Sec. 4: attitude NMPC at 100 Hz (dt = 0.01 s)
  position_hz: 10             # [Hz] paper Sec. 4: FL position controller at 10 Hz
  fdi_hz: 1000                # [Hz] Delta_FDI of (32); may be faster than dt (paper Sec. 3.2)

trajectory:
  kind: paper                 # "feasible smooth trajectory", psi_r = 0 (Sec. 4); docs/trajectory.md

controller:
  solver: persistent
  healthy:                    # NMPC (19), Table 2 "under nominal functioning"
    horizon: 5                # N_p = 5
    Q_eta: {phi: 1.0, theta: 1.0, psi: 1.0}        # Q_eta = I_3
    Q_dtau: {phi: 0.1, theta: 0.1, psi: 0.1}       # Q_dtau = 0.1 I_3 (scaled torques, D3)
  fault:                      # NMPC (28), Table 2 "under fault of a unique stuck rotor"
    horizon: 8                # N_f = 8
    Q_eta: {phi: 1.0, theta: 1.0}                  # Q_eta-hat = I_2 (yaw not controlled)
    Q_dtau: {phi: 0.1, theta: 0.1}                 # Q_dtau-hat = 0.1 I_2
  ipopt: {max_iter: 100, tol: 1.0e-8, acceptable_tol: 1.0e-6, print_level: 0}
  position:                   # FL controller (17); gains and limits not given in the paper
    kp: {x: 4.0, y: 4.0, z: 4.0}                   # [1/s^2]
    kd: {x: 4.0, y: 4.0, z: 4.0}                   # [1/s]
    eps_max_deg: 30.0                              # [deg] |phi_r|, |theta_r| <= eps_max
    T_max_ratio: 0.9                               # [-] T_max / (4 K_T Omega_max^2)

fdi:
  mode: paper                 # the FDI in the loop switches the NMPC mode (Fig. 1)
  beta: 0.01                  # [-] threshold ratio of (42), paper Sec. 4: beta = 1e-2

noise:
  gyro_std: 0.0               # [rad/s] exact state feedback (paper: no measurement model)
  seed: 0

faults:
  - {t: 2.5, rotor: 4, alpha: hold}   # stuck at its previous speed; paper reports alpha_1 = 0.66
  - {t: 3.0, rotor: 4, alpha: 0.68}   # alpha_2 = 0.68
