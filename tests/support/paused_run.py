"""``python -m tests.support.paused_run N ARGS``: the command line, paused at plant step N.

A test hook for the few tests that need a real process: at plant step ``N`` the run
prints ``paused at step N`` on stdout and waits for a line on stdin, so that the test
can act (send a signal, try a second run into the same folder) at a known point of
the flight instead of after a sleep. A signal handler that raises (the run's own, while
it flies) ends the wait.
"""

from __future__ import annotations

import sys


def main(argv: list[str]) -> int:
    from quadftc_pyomo.cli import main as cli_main
    from quadftc_pyomo.loop import simulation

    pause_at = int(argv[0])
    step = simulation.ClosedLoop.step

    def paused_step(self, n):
        if n == pause_at:
            print(f"paused at step {n}", flush=True)
            sys.stdin.readline()
        return step(self, n)

    simulation.ClosedLoop.step = paused_step
    return cli_main(argv[1:])


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
