"""Errors that reach the user as a one-line message, never as a traceback."""

from __future__ import annotations


class UserError(Exception):
    """A mistake in the user's input (file, key, value). CLI exit code 2."""

    exit_code = 2


class ScenarioError(UserError):
    """A scenario file that does not follow the schema.

    The message names the file, the key (dotted path) and what is allowed.
    """

    def __init__(self, file: str, key: str, problem: str) -> None:
        self.file = file
        self.key = key
        self.problem = problem
        where = f"{file}: {key}" if key else file
        super().__init__(f"{where}: {problem}")


class SolverUnavailable(UserError):
    """No IPOPT could be found for the requested solve path."""

    exit_code = 3
