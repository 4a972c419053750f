"""Generated documents of ``docs/`` and their freshness checks (``make docs``)."""
