"""A stand-in ``ipopt`` executable for tests: the AMPL solver protocol over casadi's IPOPT.

No ``ipopt`` executable exists on these machines, yet the rebuild path must
work through Pyomo's ``SolverFactory('ipopt')`` where one does. The tests put
a wrapper named ``ipopt`` that runs this file on ``PATH``: it answers ``-v``,
reads ``stub.nl`` with ``casadi.NlpBuilder.import_nl``, solves it with the
IPOPT bundled in casadi (options from the ``key=value`` arguments Pyomo
passes after ``-AMPL``) and writes ``stub.sol`` in AMPL's format.
"""

from __future__ import annotations

import sys

VERSION = "Ipopt 3.14.19 (test shim over casadi), ASL(20190605)"


def _value(text: str):
    for cast in (int, float):
        try:
            return cast(text)
        except ValueError:
            pass
    return text


def main(argv: list[str]) -> int:
    if argv and argv[0] == "-v":
        print(VERSION)
        return 0
    import casadi as ca
    import numpy as np

    stub = argv[0]
    opts = {}
    for arg in argv[1:]:
        if "=" in arg:
            key, val = arg.split("=", 1)
            opts[key] = _value(val.strip('"'))
    nl = ca.NlpBuilder()
    nl.import_nl(stub, {})
    nlp = {"x": ca.vertcat(*nl.x), "f": nl.f, "g": ca.vertcat(*nl.g)}
    solver = ca.nlpsol("shim", "ipopt", nlp, {"ipopt": opts, "print_time": False,
                                                "error_on_fail": False})
    sol = solver(x0=nl.x_init, lbx=nl.x_lb, ubx=nl.x_ub, lbg=nl.g_lb, ubg=nl.g_ub)
    stats = solver.stats()
    status = stats["return_status"]
    # AMPL solve_result_num: 0-99 solved, 200-299 infeasible, 400-499 limit, 500+ failure
    code = {"Solve_Succeeded": 0, "Solved_To_Acceptable_Level": 1,
            "Infeasible_Problem_Detected": 200, "Maximum_Iterations_Exceeded": 400,
            "Maximum_CpuTime_Exceeded": 401}.get(status, 500)
    x = np.asarray(sol["x"]).ravel()
    y = np.asarray(sol["lam_g"]).ravel()
    base = stub[:-3] if stub.endswith(".nl") else stub
    with open(base + ".sol", "w") as fh:
        fh.write(f"{VERSION}: {status}\n\nOptions\n3\n1\n1\n0\n")
        fh.write(f"{len(y)}\n{len(y)}\n{len(x)}\n{len(x)}\n")
        fh.writelines(f"{float(v)!r}\n" for v in y)
        fh.writelines(f"{float(v)!r}\n" for v in x)
        fh.write(f"objno 0 {code}\n")
    print(f"EXIT: {status} ({stats['iter_count']} iterations)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
