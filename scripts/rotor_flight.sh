#!/usr/bin/env bash
# The rotor-level case matrix of docs/ROTOR_FLIGHT.md: scenarios/rotor_{helix,lemniscate,waypoints}.yaml
# × six start errors × both layouts × every registered controller, on the paper's vehicle and on every
# preset, with the default parameters and (for the H∞ structures) with `quadtrack design`'s weights
# (1,080 runs, about 45 s on 2 cores), then the page from its template. Run by scripts/reproduce.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x build/bin/quadtrack ] || bash scripts/setup.sh quadtrack
out=results/rotor_flight
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
rm -rf "$out.partial" && mkdir -p "$out.partial"
"$py" tools/rotor_cases.py build/bin/quadtrack "$out.partial" "$out.partial/rotor_flight.json" docs/data/rotor_flight_before.json
rm -rf "$out" && mv "$out.partial" "$out"
"$py" tools/render_page.py tools/templates/ROTOR_FLIGHT.md.j2 "$out/rotor_flight.json" docs/ROTOR_FLIGHT.md
echo "wrote docs/ROTOR_FLIGHT.md"
