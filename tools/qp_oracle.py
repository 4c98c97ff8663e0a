#!/usr/bin/env python3
"""Independent solutions of small QPs for the dense QP solver's tests (tests/test_qp.cpp).

Usage: qp_oracle.py CASES.json SOLUTIONS.json

CASES.json: {"cases": [{"H": [[...]], "g": [...], "A": [[...]], "b": [...]}, ...]} for
    minimise ½ zᵀHz + gᵀz subject to A z ≤ b.
SOLUTIONS.json: {"solutions": [{"status": "optimal" | "infeasible" | "unknown", "z": [...]}, ...]}.
The solver is CVXOPT's interior-point `solvers.qp` (python3-cvxopt) with its tolerances tightened far
below its defaults (1e-14, else 1e-12, else 1e-10, the first that converges), so that the oracle is
better than the 1e-8 the test asks for; "unknown" is an iterate that stopped short of every tolerance.
"""
import json
import os
import sys

from cvxopt import matrix, solvers

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import safeio  # noqa: E402

LADDER = [1e-14, 1e-12, 1e-10]  # abstol = reltol; feastol is 10x: tried in order until CVXOPT converges


def solve_once(H, g, A, b, tol):
    solvers.options.update({"show_progress": False, "abstol": tol, "reltol": tol, "feastol": 10 * tol,
                            "maxiters": 200, "refinement": 3})
    return solvers.qp(H, g, A, b) if A is not None else solvers.qp(H, g)


def solve(case):
    H = matrix(case["H"]).T  # cvxopt matrices are column-major: build from rows, then transpose
    n = H.size[0]
    g = matrix(case["g"], (n, 1))
    A = matrix(case["A"]).T if case["A"] else None
    b = matrix(case["b"], (len(case["b"]), 1)) if case["A"] else None
    best = {"status": "error", "z": []}
    for tol in LADDER:
        try:
            sol = solve_once(H, g, A, b, tol)
        except (ValueError, ArithmeticError) as e:  # "domain error": the extreme tolerance derailed it
            best.setdefault("error", str(e))
            continue
        if sol["status"] == "optimal":
            return {"status": "optimal", "z": list(sol["x"]), "tol": tol}
        if sol["x"] is not None and best["status"] == "error":
            # Stopped short of the tolerance: keep the first such iterate (from the tightest attempt).
            best = {"status": "unknown", "z": list(sol["x"]), "tol": tol}
    return best


def main(argv):
    if len(argv) != 3:
        sys.exit(__doc__.strip().splitlines()[2])
    cases = json.load(open(argv[1]))["cases"]
    out = {"solutions": [solve(c) for c in cases]}
    safeio.write_atomic(argv[2], json.dumps(out))


if __name__ == "__main__":
    main(sys.argv)
