#!/usr/bin/env bash
# docs/EMBEDDED.md: the firmware core flown processor-in-the-loop (scripts/pil.sh) on the paper's helix and
# circle, on scenarios/rotor_helix.yaml (rotors with their authority limits) and on
# scenarios/aggressive_circle.yaml with the constrained MPC (the QP), each for its whole duration; then,
# with the MPC's step spread over the ticks (controller.outer.schedule: spread), 10 s of rotor_helix through
# the Crazyflie hook (both output modes), the PX4 hook and the core's interface, and docs/CONSTRAINED_MPC.md's
# loop with N2 = 15, Nu = 5 (its own firmware build) through the core, the Crazyflie hook (both output modes)
# and the PX4 hook; the paper's
# scenarios on the host, immediate and spread, for what the spread costs; then the page from its template
# (tools/templates/EMBEDDED.md.j2) with the pil.json files in results/embedded/embedded.json. A few minutes
# after the builds. Installs what it needs (pil.sh does).
# results/embedded is replaced only under the ownership rule (docs/guarantees.md), as
# scripts/rotor_flight.sh replaces its folder.
set -euo pipefail
cd "$(dirname "$0")/.."
py="${QUADTRACK_PYTHON:-/usr/bin/python3}"
out=results/embedded
"$py" tools/safeio.py check docs/EMBEDDED.md
stage=$("$py" tools/safeio.py stage "$out")
trap 'rm -rf -- "$stage"' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP
# The first flight installs and builds what is missing (scripts/pil.sh); the others reuse its images.
bash scripts/pil.sh scenarios/paper_helix.yaml --out "$stage/paper_helix"
fw=build/firmware
images=(--firmware "$fw/qt_pil_an386.elf" --core-image "$fw/qt_core_f405.elf")
for sc in paper_circle rotor_helix; do
  build/bin/quadtrack pil "scenarios/$sc.yaml" --out "$stage/$sc" "${images[@]}"
done
# The constrained MPC (the QP) on the circle whose tilt sits on its polygon.
build/bin/quadtrack pil scenarios/aggressive_circle.yaml --set controller.outer.tilt_handling=constrained \
  --out "$stage/aggressive_circle_constrained" "${images[@]}"
# The QP's worst case found: every move on its polygon and its rate rows (a flight that cannot track and
# diverges; only its instruction counts are read).
worst=(--set controller.outer.max_tilt_rad=0.02 --set controller.outer.max_accel_rate_mps3=2)
build/bin/quadtrack pil scenarios/aggressive_circle.yaml --set controller.outer.tilt_handling=constrained "${worst[@]}" \
  --out "$stage/aggressive_circle_worst_qp" "${images[@]}"
# Two rate-limited flights whose float/double agreement the page discusses (only their ISE is read).
build/bin/quadtrack pil scenarios/aggressive_circle.yaml --set controller.outer.tilt_handling=constrained \
  --set controller.outer.max_accel_rate_mps3=5 --out "$stage/aggressive_circle_rate5" "${images[@]}"
build/bin/quadtrack pil scenarios/aggressive_circle.yaml --set controller.outer.tilt_handling=constrained \
  --set controller.outer.max_accel_rate_mps3=10.5 --set controller.outer.tilt_faces=8 \
  --out "$stage/aggressive_circle_faces8" "${images[@]}"
# Through the flight stacks' hooks and the core's interface, the MPC's step spread over the ticks, the first
# hook_s seconds of rotor_helix: the Force mode, PX4 and the core with the constrained MPC and a tilt limit
# (saturated_tilt) that its first moves sit on, from the scenario's start 0.7 m off.
hook_s=10
saturated_tilt=0.12
# Each hook's sizes from its own image (the hook over the core, as a stack's firmware links it).
cf_fw=(--firmware "$fw/qt_pil_an386.elf" --core-image "$fw/qt_crazyflie_f405.elf")
px4_fw=(--firmware "$fw/qt_pil_an386.elf" --core-image "$fw/qt_px4_f405.elf")
spread=(--set duration_s=$hook_s --set controller.outer.schedule=spread)
saturated=(--set controller.outer.tilt_handling=constrained --set controller.outer.max_tilt_rad=$saturated_tilt)
build/bin/quadtrack pil scenarios/rotor_helix.yaml "${spread[@]}" --hook crazyflie --cf-output force_torque \
  --out "$stage/hook_cf_ft" "${cf_fw[@]}"
build/bin/quadtrack pil scenarios/rotor_helix.yaml "${spread[@]}" "${saturated[@]}" --hook crazyflie --cf-output force \
  --out "$stage/hook_cf_force" "${cf_fw[@]}"
# controlModeForce with the force-torque flight's settings: what of its ISE difference is the output mode's.
build/bin/quadtrack pil scenarios/rotor_helix.yaml "${spread[@]}" --hook crazyflie --cf-output force \
  --out "$stage/hook_cf_force_clamp" "${cf_fw[@]}"
# PX4's gyro at 2 kHz, above the core's 1 kHz, with jittered timestamps (the simulation at 0.5 ms, so that
# each sample sees the plant); at the inner rate a jittered sample can land in its predecessor's period.
build/bin/quadtrack pil scenarios/rotor_helix.yaml "${spread[@]}" "${saturated[@]}" --hook px4 --px4-rates 2000,250,250 \
  --px4-jitter-us 50 --set simulation.dt_s=0.0005 --out "$stage/hook_px4" "${px4_fw[@]}"
build/bin/quadtrack pil scenarios/rotor_helix.yaml "${spread[@]}" "${saturated[@]}" --hook core \
  --out "$stage/hook_core" "${images[@]}"
# docs/CONSTRAINED_MPC.md's loop: the lead, N2 = 15, Nu = 5, the constrained QP (pil.sh builds its image),
# spread, through the core's interface, the Crazyflie hook in both output modes and the PX4 hook.
long=(--set controller.outer.tilt_handling=constrained --set controller.outer.feedforward_lead_s=0.25
      --set controller.outer.horizon_N2=15 --set controller.outer.control_horizon_Nu=5)
bash scripts/pil.sh scenarios/aggressive_circle.yaml "${long[@]}" --set controller.outer.schedule=spread --out "$stage/long_horizon"
bash scripts/pil.sh scenarios/aggressive_circle.yaml "${long[@]}" --set controller.outer.schedule=spread --hook crazyflie \
  --cf-output force_torque --out "$stage/long_horizon_cf"
# The Force mode and PX4 need a rotor table (aggressive_circle is in wrench mode): the same settings on the
# first hook_s seconds of rotor_helix, with the hook flights' tilt limit.
bash scripts/pil.sh scenarios/rotor_helix.yaml "${long[@]}" "${spread[@]}" --set controller.outer.max_tilt_rad=$saturated_tilt \
  --hook crazyflie --cf-output force --out "$stage/long_horizon_cf_force"
bash scripts/pil.sh scenarios/rotor_helix.yaml "${long[@]}" "${spread[@]}" --set controller.outer.max_tilt_rad=$saturated_tilt \
  --hook px4 --px4-rates 2000,250,250 --px4-jitter-us 50 --set simulation.dt_s=0.0005 --out "$stage/long_horizon_px4"
# What the spread costs in tracking: the paper's scenarios on the host in double, immediate and spread.
for sc in paper_helix paper_circle paper_helix_no_integral circle_uncertainty helix_turbulence; do
  for schedule in immediate spread; do
    build/bin/quadtrack run "scenarios/$sc.yaml" --set controller.outer.schedule=$schedule --out "$stage/host_${sc}_$schedule" > /dev/null
  done
done
"$py" - "$stage" "${worst[*]}" "${long[*]}" "$hook_s" "$saturated_tilt" <<'PY'
import json, os, sys
sys.path.insert(0, "tools")
import safeio
stage = sys.argv[1]
flights = []
for name, shown in (("paper_helix", "paper_helix"), ("paper_circle", "paper_circle"), ("rotor_helix", "rotor_helix"),
                    ("aggressive_circle_constrained", "aggressive_circle (constrained)")):
    j = json.load(open(os.path.join(stage, name, "pil.json")))
    j["name"] = shown
    flights.append(j)
data = {"flights": flights, "targets": flights[0]["targets"], "clock_hz": 168e6, "loop_hz": 1000.0,
        # Cycles per instruction assumed for the budget: 1 (every instruction single-cycle, as most integer and
        # FPU instructions are on a Cortex-M4F with zero wait states) to 6 (every fetch missing the ART cache
        # with the 5 wait states RM0090 gives at 168 MHz); sources on the page.
        "cpi": [1.0, 2.0, 6.0]}
worst = json.load(open(os.path.join(stage, "aggressive_circle_worst_qp", "pil.json")))
def spread(name):
    j = json.load(open(os.path.join(stage, name, "pil.json")))
    runs = [j["ise_firmware"], j["ise_host"], j["ise_host_f32"]]
    ise = [r["position"] for r in runs]
    return {"statuses": sorted({r["status"] for r in runs}), "outcomes": [r["outcome"] for r in runs],
            "position_ise": ise,
            "spread": (max(ise) - min(ise)) / min(ise)}
data["rate5"] = spread("aggressive_circle_rate5")
data["faces8"] = spread("aggressive_circle_faces8")
data["worst_qp"] = {"status": worst["status"], "outcome": worst["outcome"],
                    "instructions": worst["instructions"]["mpc_constrained"], "sets": sys.argv[2]}
# Every flight this script made, for the cost table: each update kind it ran, at each CPI.
data["all_flights"] = []
for name, shown in (("paper_helix", "paper_helix"), ("paper_circle", "paper_circle"), ("rotor_helix", "rotor_helix"),
                    ("aggressive_circle_constrained", "aggressive_circle (constrained)"),
                    ("aggressive_circle_worst_qp", "aggressive_circle (constrained, the QP's worst case)"),
                    ("aggressive_circle_rate5", "aggressive_circle (constrained, rate limit 5 m/s³)"),
                    ("aggressive_circle_faces8", "aggressive_circle (constrained, 8 faces, 10.5 m/s³)")):
    j = json.load(open(os.path.join(stage, name, "pil.json")))
    data["all_flights"].append({"name": shown, "outcome": j["outcome"], "instructions": j["instructions"],
                                "tilt_clamped_fraction": j["tilt_clamped_fraction"]})
def flight(name, shown):
    j = json.load(open(os.path.join(stage, name, "pil.json")))
    j["name"] = shown
    return j
core = flight("hook_core", "core (qt_core.h), constrained")
cf_ft, cf_f = flight("hook_cf_ft", "controlModeForceTorque"), flight("hook_cf_force", "controlModeForce, constrained")
px4 = flight("hook_px4", "PX4 module, constrained")
data["hook_tables"] = [{"title": "Crazyflie (`--hook crazyflie`)", "flights": [cf_ft, cf_f]},
                       {"title": "PX4 (`--hook px4`)", "flights": [px4]},
                       {"title": "The core's interface (`--hook core`)", "flights": [core]}]
data["hook_flights"] = [cf_ft, cf_f, px4, core]
data["cf_force_clamp"] = flight("hook_cf_force_clamp", "controlModeForce, clamp")
st = px4["stack"]
data["hooks_px4_rates"] = "%g Hz, attitude and local position at %g and %g Hz" % (st["gyro_hz"], st["attitude_hz"], st["local_position_hz"])
# The targets of a tick the MPC never blocks: each stack call and the Crazyflie's stack.
data["hook_duration_s"] = float(sys.argv[4])
data["saturated_tilt_rad"] = float(sys.argv[5])
data["hook_targets"] = {"every_update_max_instructions": 10000, "stack_bytes": 1536}
lh = flight("long_horizon", "aggressive_circle (constrained, lead 0.25 s, N2 = 15, Nu = 5)")
lh["sets"] = sys.argv[3] + " --set controller.outer.schedule=spread"
data["long_horizon"] = lh
data["long_flights"] = [lh, flight("long_horizon_cf", "through the Crazyflie hook (controlModeForceTorque)"),
                        flight("long_horizon_cf_force", "rotor_helix through the Crazyflie hook (controlModeForce)"),
                        flight("long_horizon_px4", "rotor_helix through the PX4 hook")]
data["long_flights"][0]["name"] = "through the core's interface"
def host(name):
    m = json.load(open(os.path.join(stage, name, "metrics.json")))
    return {"status": m["status"], "ise": m["ise"]["x"] + m["ise"]["y"] + m["ise"]["z"],
            "rms": (m["rmse"]["x"] ** 2 + m["rmse"]["y"] ** 2 + m["rmse"]["z"] ** 2) ** 0.5}
data["spread_cost"] = [{"scenario": sc, "immediate": host(f"host_{sc}_immediate"), "spread": host(f"host_{sc}_spread")}
                       for sc in ("paper_helix", "paper_circle", "paper_helix_no_integral", "circle_uncertainty",
                                  "helix_turbulence")]
safeio.write_atomic(os.path.join(stage, "embedded.json"), json.dumps(data, indent=2) + "\n")
PY
"$py" tools/safeio.py publish "$stage" "$out" "scripts/embedded.sh"
trap - EXIT
"$py" tools/render_page.py tools/templates/EMBEDDED.md.j2 "$out/embedded.json" docs/EMBEDDED.md
echo "wrote docs/EMBEDDED.md"
