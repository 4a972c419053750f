"""The paper's claims: targets, checks against run summaries, and the rendered table."""
