#!/usr/bin/env bash
# The main job: set up, build, and reproduce the paper's experiments. Writes results/ (runs, figures,
# RESULTS.md) and refreshes docs/RESULTS.md and docs/figures/; then measures the H∞ loop's L2 gain
# (results/l2gain/, docs/HINF.md), compares every controller (results/compare/, docs/COMPARISON.md) and
# runs the robustness campaigns (results/robustness/, docs/ROBUSTNESS.md) and the rotor-level cases
# (results/rotor_flight/, docs/ROTOR_FLIGHT.md), flies the constrained outer loop (results/constrained_mpc/,
# docs/CONSTRAINED_MPC.md) and the paper's controller under fast yaw (results/yaw_tracking/, docs/YAW_TRACKING.md), and measures how the verdicts depend on the paper's open settings
# (results/sensitivity/, docs/SENSITIVITY.md). Writes results/report.html, an index of interactive pages
# (`quadtrack view`). Ends with a one-line verdict per claim.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh quadtrack  # the binary only: no tests, fuzzers or benchmarks
build/bin/quadtrack reproduce --out results --docs docs "$@"
build/bin/quadtrack l2gain scenarios/paper_helix.yaml --out results/l2gain --docs docs
build/bin/quadtrack compare scenarios/paper_helix.yaml scenarios/paper_circle.yaml scenarios/circle_uncertainty.yaml \
  scenarios/lemniscate.yaml scenarios/hover_steps.yaml --out results/compare --docs docs
bash scripts/robustness.sh
bash scripts/rotor_flight.sh
bash scripts/constrained_mpc.sh
bash scripts/yaw_tracking.sh
build/bin/quadtrack sensitivity scenarios/paper_circle.yaml scenarios/paper_circle_baseline.yaml \
  --out results/sensitivity --docs docs
# One self-contained interactive page per result (offline: plotly.js is embedded), and an index.
build/bin/quadtrack view results/paper_helix results/paper_helix_no_integral results/paper_circle_plus40 \
  results/paper_circle_baseline_plus40 results/compare results/robustness/circle_vertices_proposed \
  results/robustness/circle_vertices_baseline results/robustness/circle_lhs_proposed results/robustness/circle_lhs_baseline \
  results/robustness/helix_turbulence_proposed results/robustness/helix_turbulence_baseline --out results/report.html
"${QUADTRACK_PYTHON:-/usr/bin/python3}" tools/doc_tables.py build/bin/quadtrack docs/scenario.md  # the key tables
"${QUADTRACK_PYTHON:-/usr/bin/python3}" tools/summary.py results
