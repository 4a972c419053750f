"""Where the claims hold: the open choices swept, checks that can fail, and sensor noise.

* :mod:`.choices` -- the campaigns over the trajectory family and the open choices;
* :mod:`.holds` -- shares of the family and "holds when" conditions per claim;
* :mod:`.checks` -- C9 and C10 on a run's log;
* :mod:`.roc` -- false alarms and detection delay over beta x noise level;
* ``python -m quadftc_pyomo.studies.sweeps`` (``make sweeps``) runs them into ``results/``.
"""
