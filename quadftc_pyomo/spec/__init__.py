"""The scenario file: its settings, their schema, and loading and checking it."""
