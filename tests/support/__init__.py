"""Helpers for the tests: an attitude-only closed loop, an ``ipopt`` executable stand-in."""
