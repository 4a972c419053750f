"""What a run leaves behind: ``summary.json``, the figures and the run folder."""
