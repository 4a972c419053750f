"""Fault campaigns: many cases of one base scenario, on a local pool or a Dask cluster.

A campaign file (docs/campaign.md) names a base scenario and axes (stuck
rotor, stuck value, fault time, a second event, controller variant,
trajectory, baseline, seed, or any dotted scenario key); the cases are their
product. Modules, in the order a campaign uses them:

* :mod:`.spec` -- the campaign file, validated;
* :mod:`.cases` -- the product of the axes, each case a resolved scenario and its hash;
* :mod:`.pool`, :mod:`.dask_exec`, :mod:`.worker` -- where the cases run;
* :mod:`.store`, :mod:`.metrics` -- one row per case, appended as it finishes;
* :mod:`.engine`, :mod:`.command` -- the campaign run and its command line;
* :mod:`.analysis`, :mod:`.report` -- the feasibility boundary, report.md and figures.

The command line imports this package to build its parser, so nothing heavy
is imported here: import from the modules themselves.
"""
