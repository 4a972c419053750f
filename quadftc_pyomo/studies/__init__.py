"""Studies around the reproduction: the paper's claims, sweeps, campaigns, the trajectory
family, feasibility, real motors, gyro noise and the solver benchmark."""
