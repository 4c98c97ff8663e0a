#!/usr/bin/env bash
# docs/CONSTRAINED_MPC.md: scenarios/aggressive_circle.yaml flown with the tilt limit clamped after the
# unconstrained MPC and inside the MPC's QP (controller.outer.tilt_handling), five runs, a few seconds.
# Run by scripts/reproduce.sh. results/constrained_mpc is replaced only under the ownership rule (README.md,
# "Guarantees"): the runs are built in a private staging folder beside it (tools/safeio.py stage), which a
# failure or an interrupt removes, and published with their manifest (tools/safeio.py publish); a folder
# or page of yours there is refused (exit 2) before any work.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bin/quadtrack ] || bash scripts/setup.sh quadtrack
out=results/constrained_mpc
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
mkdir -p docs/figures
"$py" tools/safeio.py check docs/CONSTRAINED_MPC.md docs/figures/constrained_mpc.png
stage=$("$py" tools/safeio.py stage "$out")
trap 'rm -rf -- "$stage"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP
"$py" tools/constrained_mpc.py build/bin/quadtrack "$stage" "$stage/constrained_mpc.json" docs/figures/constrained_mpc.png
"$py" tools/safeio.py publish "$stage" "$out" "scripts/constrained_mpc.sh"
trap - EXIT
"$py" tools/render_page.py tools/templates/CONSTRAINED_MPC.md.j2 "$out/constrained_mpc.json" docs/CONSTRAINED_MPC.md
echo "wrote docs/CONSTRAINED_MPC.md"
