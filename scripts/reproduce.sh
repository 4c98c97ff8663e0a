#!/usr/bin/env bash
# The main job: set up, build, and reproduce the paper's experiments. Writes results/ (runs, figures,
# RESULTS.md) and refreshes docs/RESULTS.md and docs/figures/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
build/bin/quadtrack reproduce --out results --docs docs "$@"
