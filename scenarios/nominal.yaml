# Nominal functioning over the paper's 4 s run (Sec. 4, before any fault): the
# healthy NMPC (19) only. Reference for the fault scenarios and for timing the
# healthy NMPC against the paper's 49.5 ms per step (Sec. 4, Fig. 7).
# Omitted keys take their defaults (Table 2, Sec. 4; docs/scenario.md).
name: nominal
description: No fault; the paper's trajectory flown with the healthy NMPC (19) for 4 s.
duration: 4.0                 # [s] as the paper's run

rates: {plant_hz: 1000, attitude_hz: 100, position_hz: 10, fdi_hz: 1000}   # Sec. 4, docs/scenario.md
trajectory: {kind: paper}

controller:
  healthy:                    # NMPC (19), Table 2 "under nominal functioning"
    horizon: 5                # N_p = 5
    Q_eta: {phi: 1.0, theta: 1.0, psi: 1.0}        # Q_eta = I_3
    Q_dtau: {phi: 0.1, theta: 0.1, psi: 0.1}       # Q_dtau = 0.1 I_3

fdi: {mode: paper, beta: 0.01}   # FDI stays on: it must raise no false alarm (beta, Sec. 4)

faults: []
