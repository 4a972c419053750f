# The paper's fault timeline (alpha_change.yaml) with a noisy gyro: white noise
# of 2 mrad/s per sample on the body rates seen by the FDI and the NMPC (the
# paper gives no measurement model; docs/decisions.md D11). The observer (32)
# differentiates the rates, so the FDI runs at the control period
# (Delta_FDI = 10 ms): at 1 ms this noise alone crosses the threshold (42)
# (results/noise_study.md). Not in the paper; our choice.
name: noisy_gyro
description: alpha_change with 2 mrad/s gyro noise and the FDI at 100 Hz.
duration: 4.0                 # [s]

rates: {plant_hz: 1000, attitude_hz: 100, position_hz: 10, fdi_hz: 100}
trajectory: {kind: paper}
noise: {gyro_std: 0.002, seed: 1}   # [rad/s], seed of the noise generator

faults:
  - {t: 2.5, rotor: 4, alpha: hold}
  - {t: 3.0, rotor: 4, alpha: 0.68}
