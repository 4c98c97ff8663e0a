#!/usr/bin/env bash
# The robustness campaigns of docs/ROBUSTNESS.md: the paper's circle over the ±40 % box (16 vertices and
# 1,000 Latin-hypercube samples) for the proposed controller and the baseline, and the helix in Dryden
# turbulence with sensor noise and delay (200 Monte Carlo samples) for both. Then writes the page (the numbers to results/robustness/robustness.json, the page from its template).
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bin/quadtrack ] || bash scripts/setup.sh quadtrack
q=build/bin/quadtrack
out=results/robustness
base=(--set controller.type=fully_actuated_hinf_mpcxyz)  # its R_z defaults to the frozen tune-baseline result
for ctl in proposed baseline; do
  extra=(); [ "$ctl" = baseline ] && extra=("${base[@]}")
  $q sweep scenarios/circle_uncertainty.yaml --sampling vertices "${extra[@]}" --out "$out/circle_vertices_$ctl"
  $q sweep scenarios/circle_uncertainty.yaml --sampling lhs --samples 1000 "${extra[@]}" --out "$out/circle_lhs_$ctl"
  $q sweep scenarios/helix_turbulence.yaml "${extra[@]}" --out "$out/helix_turbulence_$ctl"
done
mkdir -p docs/figures/robustness
for d in "$out"/*/; do
  n=$(basename "$d")
  [ -f "$d/figures/ise_distributions.png" ] && cp "$d/figures/ise_distributions.png" "docs/figures/robustness/${n}_ise.png"
done
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
"$py" tools/robustness_data.py "$out" docs "$out/robustness.json" "${base[@]}"
"$py" tools/render_page.py tools/templates/ROBUSTNESS.md.j2 "$out/robustness.json" docs/ROBUSTNESS.md
echo "wrote docs/ROBUSTNESS.md"
