"""The controller of Fig. 1: reference, position loop (17), attitude NMPCs (19)-(28),
speed calculator (21)-(26), FDI (29)-(43), mode switch and the multi-rate FTC module.

Submodules are imported by path; this package imports nothing, so that
:mod:`quadftc_pyomo.spec` can read the solve-path registry without loading the
controller.
"""
