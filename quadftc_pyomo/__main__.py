"""``python -m quadftc_pyomo``: see :mod:`quadftc_pyomo.cli`.

Ctrl-C or SIGTERM while the command line is still importing (its first half
second) ends it with one line and exit 130 / 143, never a traceback.
"""

import sys


def entry() -> int:
    """Import the command line and run it; a stop during the imports is one line."""
    try:
        from .stops import EXIT_CODES, StopRequested, startup_handlers

        startup_handlers()
        try:
            from .cli import main
        except (KeyboardInterrupt, StopRequested) as exc:
            sys.stderr.write("interrupted\n")
            return EXIT_CODES.get(getattr(exc, "signum", None), 130)
    except KeyboardInterrupt:  # before the stop handling itself was imported
        sys.stderr.write("interrupted\n")
        return 130
    return main()


if __name__ == "__main__":
    sys.exit(entry())
