"""reference.spline: minimum_snap against RotorPy's MinSnap problem, solved here independently.

RotorPy's MinSnap (rotorpy/trajectories/minsnap.py at 9b760b8) fits, per axis, one degree-7 polynomial
per segment, x_i(τ) = Σ c_k τ^k on τ ∈ [0, T_i], minimising Σ_i ∫ (x_i⁗)² dτ subject to: the waypoints at
both ends of every segment; the velocity, acceleration, jerk and snap continuous at interior knots; zero
velocity, acceleration and jerk at the first and last point; and x_i'(T_i/2) ≤ v_max (3 m/s by default)
at every segment's midpoint. This file builds that problem from the statement above (not from RotorPy's
code) and solves it two ways:
- the equality-constrained part by its KKT system (numpy), which our spline must equal to rounding;
- the whole problem, with the midpoint speed bound, by cvxopt's QP solver (what MinSnap calls), which
  our spline equals to the solver's tolerance wherever the bound is inactive, as on MinSnap's example.
A third test flies unequal segments from a late start with a yaw at every point (the yaw is the same
spline, plus reference.yaw_rad), against the KKT oracle of x, y, z and ψ.
Our spline is read from `quadtrack run`'s trajectory.csv (x_ref, y_ref, z_ref at 1 kHz, 9 significant
digits), so the test holds the shipped binary's reference, not a re-implementation of it.

Each comparison has a counterpart just outside its edge: the minimum-jerk spline through the same points
is far from MinSnap's, and a speed bound that is active moves MinSnap's solution away from ours (the
difference the schema's description of reference.spline states)."""
import csv
import math
import os
import subprocess

import numpy as np
import pytest

SRC = os.environ.get("QUADTRACK_SOURCE_DIR") or os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BIN = os.environ.get("QUADTRACK_BIN") or os.path.join(SRC, "build", "bin", "quadtrack")
MINSNAP = os.path.join(SRC, "scenarios", "rotorpy_minsnap.yaml")
needs_bin = pytest.mark.skipif(not os.access(BIN, os.X_OK), reason=f"the quadtrack binary is not built ({BIN})")

DEGREE = 7
N = DEGREE + 1
# MinSnap's example: its waypoints, and each segment's length over v_avg = 1 m/s.
POINTS = np.array([[0, 0, 0], [1, 0.5, 0.5], [0, 1, 1], [-1, 0.5, 0.5], [0, 0, 0]], dtype=float)


def durations(points, v_avg=1.0):
    return np.linalg.norm(np.diff(points, axis=0), axis=1) / v_avg


def row(tau, d):
    """The d-th derivative of [1 τ τ² … τ⁷] at τ."""
    r = np.zeros(N)
    for k in range(d, N):
        r[k] = math.factorial(k) / math.factorial(k - d) * tau ** (k - d)
    return r


def snap_cost(T):
    """∫_0^T (x⁗)² dτ = cᵀ H c for x = Σ c_k τ^k."""
    H = np.zeros((N, N))
    for i in range(4, N):
        for j in range(4, N):
            a = math.factorial(i) / math.factorial(i - 4) * math.factorial(j) / math.factorial(j - 4)
            H[i, j] = a * T ** (i + j - 7) / (i + j - 7)
    return H


def problem(values, T):
    """The cost P, the equalities A c = b and the midpoint rows G (G c ≤ v_max) of one axis."""
    m = len(T)
    P = np.zeros((N * m, N * m))
    A, b, G = [], [], []
    for i in range(m):
        P[N * i:N * i + N, N * i:N * i + N] = snap_cost(T[i])

        def put(r, seg):
            full = np.zeros(N * m)
            full[N * seg:N * seg + N] = r
            return full

        A.append(put(row(0, 0), i)); b.append(values[i])
        A.append(put(row(T[i], 0), i)); b.append(values[i + 1])
        if i + 1 < m:
            for d in range(1, 5):  # velocity, acceleration, jerk and snap continuous at the knot
                A.append(put(row(T[i], d), i) - put(row(0, d), i + 1)); b.append(0.0)
        G.append(put(row(T[i] / 2, 1), i))
    for d in range(1, 4):  # at rest, with zero jerk, at both ends
        A.append(np.concatenate([row(0, d), np.zeros(N * (m - 1))])); b.append(0.0)
        A.append(np.concatenate([np.zeros(N * (m - 1)), row(T[-1], d)])); b.append(0.0)
    return P, np.array(A), np.array(b), np.array(G)


def solve_equalities(P, A, b):
    n, k = P.shape[0], A.shape[0]
    K = np.block([[P, A.T], [A, np.zeros((k, k))]])
    return np.linalg.solve(K, np.concatenate([np.zeros(n), b]))[:n]


def solve_with_speed_bound(P, A, b, G, v_max):
    cvxopt = pytest.importorskip("cvxopt")
    from cvxopt import solvers
    solvers.options["show_progress"] = False
    h = np.full(G.shape[0], float(v_max))
    sol = solvers.qp(cvxopt.matrix(P), cvxopt.matrix(np.zeros(P.shape[0])), cvxopt.matrix(G), cvxopt.matrix(h),
                     cvxopt.matrix(A), cvxopt.matrix(b))
    assert sol["status"] == "optimal", sol["status"]
    return np.array(sol["x"]).ravel()


def evaluate(coeffs, T, t, start=0.0):
    """The piecewise polynomial at times t (held at the first point before `start`, at the last after the end)."""
    knots = start + np.concatenate([[0.0], np.cumsum(T)])
    out = np.empty_like(t)
    for j, tj in enumerate(t):
        i = min(max(np.searchsorted(knots, tj, side="right") - 1, 0), len(T) - 1)
        tau = min(max(tj - knots[i], 0.0), T[i])
        out[j] = row(tau, 0) @ coeffs[N * i:N * i + N]
    return out


def oracle(v_max=None):
    """MinSnap's x, y, z coefficients: the KKT solution, or cvxopt's with the midpoint speed bound."""
    T = durations(POINTS)
    axes = []
    for a in range(3):
        P, A, b, G = problem(POINTS[:, a], T)
        axes.append(solve_equalities(P, A, b) if v_max is None else solve_with_speed_bound(P, A, b, G, v_max))
    return T, axes


def our_reference(tmp_path, spline, scenario=MINSNAP, duration=5.5, columns=("x_ref", "y_ref", "z_ref")):
    out = tmp_path / (spline + os.path.basename(scenario))
    r = subprocess.run([BIN, "run", str(scenario), "--out", str(out), "--no-figures", "--set", f"duration_s={duration}",
                        "--set", "simulation.log_rate_hz=1000", "--set", f"reference.spline={spline}"],
                       capture_output=True, text=True, timeout=300, cwd=SRC)
    assert r.returncode == 0, r.stdout + r.stderr
    with open(out / "trajectory.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(x["t"]) for x in rows])
    return t, np.array([[float(x[c]) for c in columns] for x in rows])


def deviation(t, ours, T, axes):
    return max(np.max(np.abs(ours[:, a] - evaluate(axes[a], T, t))) for a in range(3))


def test_the_kkt_oracle_is_minsnaps_problem():
    # The oracle itself: every equality holds, its midpoint speeds are inside MinSnap's default 3 m/s (so the
    # bound is inactive on the example), and it is C⁶ at the interior knots although only C⁴ was imposed:
    # the minimum of ∫(x⁗)² through fixed points is a degree-7 spline with derivatives 1..6 continuous (the
    # natural conditions), which is what quadtrack's banded solve imposes directly. Tolerances: rounding of a
    # 40x40 solve with entries up to 7!·T⁰ ≈ 5040 (1e-9), and 1e-6 relative on the jumps of the 5th and 6th derivatives.
    T = durations(POINTS)
    for a in range(3):
        P, A, b, G = problem(POINTS[:, a], T)
        c = solve_equalities(P, A, b)
        assert np.max(np.abs(A @ c - b)) < 1e-9
        assert np.max(np.abs(G @ c)) < 3.0
        for i in range(len(T) - 1):
            for d in (5, 6):
                left, right = row(T[i], d) @ c[N * i:N * i + N], row(0, d) @ c[N * (i + 1):N * (i + 2)]
                assert abs(left - right) <= 1e-6 * max(1.0, abs(left)), (a, i, d, left, right)


@needs_bin
def test_the_minimum_snap_spline_is_minsnaps_polynomial(tmp_path):
    # KKT oracle: 1e-8 m covers the CSV's 9 significant digits (5e-9 m on positions of 1 m and more, where
    # the 9th digit is the 8th decimal) and both solves' rounding (~1e-13 m).
    t, ours = our_reference(tmp_path, "minimum_snap")
    T, axes = oracle()
    assert deviation(t, ours, T, axes) < 1e-8
    # MinSnap's own problem with its default 3 m/s midpoint bound (inactive here), by cvxopt: the same 1e-8 m
    # (cvxopt's solution is within 1e-13 m of the KKT one here, far inside its default 1e-7 tolerances).
    T, axes = oracle(v_max=3.0)
    assert deviation(t, ours, T, axes) < 1e-8


@needs_bin
def test_just_outside_the_edges_the_comparison_fails(tmp_path):
    # The minimum-jerk spline through the same points at the same times is another curve: its jerk is free
    # at both ends, and it swings less wide between the points. More than 1 mm away from MinSnap's (measured
    # 0.23 m), so the test above can fail.
    t, jerk = our_reference(tmp_path, "minimum_jerk")
    T, axes = oracle()
    assert deviation(t, jerk, T, axes) > 1e-3
    # An active midpoint speed bound (0.5 m/s: below the example's midpoint speeds) moves MinSnap's solution
    # away from ours: the bound is what reference.spline leaves out.
    t, snap = our_reference(tmp_path, "minimum_snap")
    T, axes = oracle(v_max=0.5)
    assert deviation(t, snap, T, axes) > 1e-3


@needs_bin
def test_unequal_segments_a_late_start_and_the_yaw_are_minsnaps_too(tmp_path):
    # MinSnap's example has four equal segments from t = 0; here the segments are 0.8, 2.1 and 1.3 s from
    # t = 0.5 s (the scaling between segments of quadtrack's banded solve), with a yaw at every point and a
    # constant reference.yaw_rad of 0.1 rad added: x, y, z and ψ against the KKT oracle of each, the same
    # 1e-8 bound (9 significant digits of values up to 2.5).
    times = np.array([0.5, 1.3, 3.4, 4.7])
    points = np.array([[0, 0, 1], [1, -0.5, 1.5], [2.5, 1, 1], [0, 0, 2]], dtype=float)
    yaws = np.array([0.0, 1.0, -0.7, 0.4])
    lines = ["name: oracle", "duration_s: 5.5", "vehicle: {preset: hummingbird}",
             "initial_state: {position_m: [0, 0, 1]}", "reference:", "  type: waypoints", "  yaw_rad: 0.1", "  points:"]
    lines += ["    - {t_s: %r, position_m: [%r, %r, %r], yaw_rad: %r}" % (t, *p, y) for t, p, y in zip(times, points, yaws)]
    scenario = tmp_path / "unequal.yaml"
    scenario.write_text("\n".join(lines) + "\n")
    t, ours = our_reference(tmp_path, "minimum_snap", scenario, columns=("x_ref", "y_ref", "z_ref", "psi_ref"))
    T = np.diff(times)
    for a, values in enumerate([points[:, 0], points[:, 1], points[:, 2], yaws]):
        P, A, b, _ = problem(values, T)
        want = evaluate(solve_equalities(P, A, b), T, t, start=times[0]) + (0.1 if a == 3 else 0.0)
        assert np.max(np.abs(ours[:, a] - want)) < 1e-8, a
    # Just outside: the same points at MinSnap's equal segments (a time-scaling fault would look like this).
    P, A, b, _ = problem(points[:, 0], np.full(3, T.mean()))
    assert np.max(np.abs(ours[:, 0] - evaluate(solve_equalities(P, A, b), np.full(3, T.mean()), t, start=times[0]))) > 1e-3
