"""quadftc_pyomo: hierarchical fault-tolerant control of a quadcopter under a stuck rotor.

Reproduces "Hierarchical Control of a Quadcopter under Stuck Actuator Fault":
a feedback-linearisation position controller (17), attitude NMPCs in Pyomo
(19)-(28) solved with IPOPT, a speed calculator (21)-(26) and an FDI module
(29)-(43).
"""

__version__ = "0.1.0"
