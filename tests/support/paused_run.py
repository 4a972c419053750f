"""``python -m tests.support.paused_run N ARGS``: the command line, paused at plant step N.

A test hook for the few tests that need a real process: at plant step ``N`` the run
prints ``paused at step N`` on stdout and waits for a line on stdin, so that the test
can act (send a signal, try a second run into the same folder) at a known point of
the flight instead of after a sleep. A signal handler that raises (the run's own, while
it flies) ends the wait.

``python -m tests.support.paused_run rows=K ARGS`` pauses a campaign instead, after
its K-th row is in the store (``paused after K rows``).
"""

from __future__ import annotations

import sys


def main(argv: list[str]) -> int:
    from quadftc_pyomo.cli import main as cli_main
    from quadftc_pyomo.loop import simulation

    if argv[0].startswith("rows="):
        from quadftc_pyomo.studies.campaign.store import Store

        rows, append = int(argv[0][5:]), Store.append
        written = []

        def paused_append(self, row):
            append(self, row)
            written.append(row)
            if len(written) == rows:
                print(f"paused after {rows} rows", flush=True)
                sys.stdin.readline()

        Store.append = paused_append
        return cli_main(argv[1:])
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
