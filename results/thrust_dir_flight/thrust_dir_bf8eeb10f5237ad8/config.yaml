# Resolved scenario (all defaults filled in), written by quadftc_pyomo 0.1.0
# from campaigns/thrust_dir_grid.yaml: case 39 (plant=realistic, baseline=thrust_dir, rotor=1, alpha=0.65, fault_time=1.1). Schema: docs/scenario.md
schema_version: 7
name: thrust_dir_grid
duration: 9.1
description: ''
vehicle:
  m: 0.028
  Jx: 1.4e-05
  Jy: 1.4e-05
  Jz: 2.2e-05
  L: 0.065
  K_T: 3.16e-10
  b: 7.94e-12
  Omega_max: 22000.0
  g: 9.81
  tau_m: 0.0
  physics: realistic
  rotor_drag: true
  k_d: 1.02506e-06
  induced_inflow: true
  k_z: 7.553e-07
  rotor_gyro: true
  J_r: 5.0e-08
rates:
  plant_hz: 1000.0
  attitude_hz: 100.0
  position_hz: 10.0
  fdi_hz: 1000.0
trajectory:
  kind: paper
controller:
  kind: thrust_dir
  options: {}
  solver: sqp
  cost_reading: d4
  healthy:
    horizon: 5
    Q_eta:
      phi: 1.0
      theta: 1.0
      psi: 1.0
    Q_dtau:
      phi: 0.1
      theta: 0.1
      psi: 0.1
  fault:
    horizon: 8
    Q_eta:
      phi: 1.0
      theta: 1.0
    Q_dtau:
      phi: 0.1
      theta: 0.1
  ipopt:
    max_iter: 100
    tol: 1.0e-08
    acceptable_tol: 1.0e-06
    print_level: 0
  position:
    kp:
      x: 4.0
      y: 4.0
      z: 4.0
    kd:
      x: 4.0
      y: 4.0
      z: 4.0
    eps_max_deg: 30.0
    T_max_ratio: 0.9
    inversion: position
  rotor_model: instant
  tau_m: vehicle
  model_terms: false
  thrust_dir:
    period_steps: 2
    horizon: 10
    Q_n: 1.0
    Q_dtau:
      phi: 0.1
      theta: 0.1
    reference: direction
    fast_position: true
    hold_when_clipped: true
    rates_from_angles: true
    alpha_offset: 0.0
fdi:
  mode: paper
  beta: 0.01
  model_terms: false
faults:
- t: 1.1
  rotor: 1
  alpha: 0.65
noise:
  gyro_std: 0.0
  gyro_bias_std: 0.0
  gyro_range: 34.90658503988659
  attitude_std: 0.0
  attitude_bias_std: 0.0
  position_std: 0.0
  position_bias_std: 0.0
  velocity_std: 0.0
  velocity_bias_std: 0.0
  seed: 0
settle:
  tol: 0.02
  over_s: 1.0
  after_fault_s: 1.5
