#!/usr/bin/env bash
# The main job: set up, build, and reproduce the paper's experiments. Writes results/ (runs, figures,
# RESULTS.md) and refreshes docs/RESULTS.md and docs/figures/; then measures the H∞ loop's L2 gain
# (results/l2gain/, docs/HINF.md), compares every controller (results/compare/, docs/COMPARISON.md) and
# runs the robustness campaigns (results/robustness/, docs/ROBUSTNESS.md) and the rotor-level cases
# (results/rotor_flight/, docs/ROTOR_FLIGHT.md), flies the constrained outer loop (results/constrained_mpc/,
# docs/CONSTRAINED_MPC.md), and measures how the verdicts depend on the paper's open settings
# (results/sensitivity/, docs/SENSITIVITY.md). Ends with a one-line verdict per claim.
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
build/bin/quadtrack sensitivity scenarios/paper_circle.yaml scenarios/paper_circle_baseline.yaml \
  --out results/sensitivity --docs docs
"${QUADTRACK_PYTHON:-/usr/bin/python3}" tools/summary.py results
