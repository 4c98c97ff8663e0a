#!/usr/bin/env bash
# docs/YAW_TRACKING.md: the paper's controller (as `quadtrack design --write` leaves it) beside
# geometric_se3 and cascade_pid on scenarios/rotorpy_yaw_circle.yaml and scenarios/rotorpy_minsnap.yaml
# (with and without the yaw swing), aerodynamics off and on, and the mechanism's switches on the circle:
# 37 runs, about half a minute on 2 cores (tools/yaw_tracking.py).
# results/yaw_tracking is replaced only under the ownership rule (docs/guarantees.md): the runs are built
# in a private staging folder beside it (tools/safeio.py stage), which a failure or an interrupt removes,
# and published with their manifest (tools/safeio.py publish); a folder or page of yours there is refused
# (exit 2) before any work.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bin/quadtrack ] || bash scripts/setup.sh quadtrack
out=results/yaw_tracking
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
mkdir -p docs/figures
"$py" tools/safeio.py check docs/YAW_TRACKING.md docs/figures/yaw_tracking.png
stage=$("$py" tools/safeio.py stage "$out")
trap 'rm -rf -- "$stage"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP
"$py" tools/yaw_tracking.py build/bin/quadtrack "$stage" "$stage/yaw_tracking.json" docs/figures/yaw_tracking.png
"$py" tools/safeio.py publish "$stage" "$out" "scripts/yaw_tracking.sh"
trap - EXIT
"$py" tools/render_page.py tools/templates/YAW_TRACKING.md.j2 "$out/yaw_tracking.json" docs/YAW_TRACKING.md
echo "wrote docs/YAW_TRACKING.md"
