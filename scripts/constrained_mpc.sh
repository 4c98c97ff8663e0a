#!/usr/bin/env bash
# docs/CONSTRAINED_MPC.md: scenarios/aggressive_circle.yaml flown with the tilt limit clamped after the
# unconstrained MPC and inside the MPC's QP (controller.outer.tilt_handling), five runs, a few seconds.
# Run by scripts/reproduce.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bin/quadtrack ] || bash scripts/setup.sh quadtrack
out=results/constrained_mpc
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
rm -rf "$out.partial" && mkdir -p "$out.partial" docs/figures
"$py" tools/constrained_mpc.py build/bin/quadtrack "$out.partial" "$out.partial/constrained_mpc.json" docs/figures/constrained_mpc.png
rm -rf "$out" && mv "$out.partial" "$out"
"$py" tools/render_page.py tools/templates/CONSTRAINED_MPC.md.j2 "$out/constrained_mpc.json" docs/CONSTRAINED_MPC.md
echo "wrote docs/CONSTRAINED_MPC.md"
