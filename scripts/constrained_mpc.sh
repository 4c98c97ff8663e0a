#!/usr/bin/env bash
# docs/CONSTRAINED_MPC.md: scenarios/aggressive_circle.yaml flown with the tilt limit clamped after the
# unconstrained MPC and inside the MPC's QP (controller.outer.tilt_handling), with two runs of a tight
# rate limit, 19 runs in a few seconds; and the flight-envelope map (tools/flight_envelope.py), 1,020 runs
# without a log, about half a minute.
# Run by scripts/reproduce.sh. results/constrained_mpc is replaced only under the ownership rule (docs/guarantees.md): the runs are built in a private staging folder beside it (tools/safeio.py stage), which a
# failure or an interrupt removes, and published with their manifest (tools/safeio.py publish); a folder
# or page of yours there is refused (exit 2) before any work.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bin/quadtrack ] || bash scripts/setup.sh quadtrack
out=results/constrained_mpc
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
mkdir -p docs/figures
"$py" tools/safeio.py check docs/CONSTRAINED_MPC.md docs/figures/constrained_mpc.png docs/figures/flight_envelope.png
stage=$("$py" tools/safeio.py stage "$out")
trap 'rm -rf -- "$stage"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP
# The flight-envelope map: 1,020 short runs (--no-log), 900 immediate and 120 spread, about 20 s on 2 cores.
mkdir -p "$stage/envelope"
"$py" tools/flight_envelope.py build/bin/quadtrack "$stage/envelope" "$stage/envelope.json" docs/figures/flight_envelope.png
"$py" tools/constrained_mpc.py build/bin/quadtrack "$stage" "$stage/constrained_mpc.json" docs/figures/constrained_mpc.png \
  "$stage/envelope.json"
"$py" tools/safeio.py publish "$stage" "$out" "scripts/constrained_mpc.sh"
trap - EXIT
"$py" tools/render_page.py tools/templates/CONSTRAINED_MPC.md.j2 "$out/constrained_mpc.json" docs/CONSTRAINED_MPC.md
echo "wrote docs/CONSTRAINED_MPC.md"
