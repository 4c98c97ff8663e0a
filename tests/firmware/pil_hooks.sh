#!/usr/bin/env bash
# Short processor-in-the-loop flights through each way the image can be called: the core's C interface
# (--hook core), the Crazyflie's out-of-tree controller hook in both output modes (controlModeForceTorque and
# controlModeForce) and the PX4 module hook (gyro at 2 kHz with timestamps jittered by up to ±50 µs, attitude
# and local position at 250 Hz, the simulation at 0.5 ms so that each gyro sample sees the plant), each 2 s
# of scenarios/rotor_helix.yaml (rotors: the Force mode and PX4's normalisation need the rotor table), all
# with the MPC's step spread over the inner updates (controller.outer.schedule: spread), which is what keeps
# each stack call within the tick's budget. Every flight flies the constrained MPC with a tilt limit of
# SATURATED_TILT_RAD from the scenario's own start, 0.7 m off, so that the QP's moves sit on the polygon
# for the first periods (checked from the logged attitude references); and the
# Crazyflie's Force mode flies docs/CONSTRAINED_MPC.md's loop too (lead 0.25 s, N2 = 15, Nu = 5), on the
# (15, 5) images this script builds beside FIRMWARE_BUILD_DIR when they are missing.
# In controlModeForceTorque the Crazyflie's power distribution (which the host models: each motor clipped at
# 0, all four shifted down at the cap) reports nothing back, so the hook gives it the wrench the core's
# mixer delivers and feeds the core what that mixer gave up. The host's double run flies what the stack's
# setpoint carries (no preview, jerk or snap), as the hook's core does (pil.json's comparator_reference).
# The host plays the stack: it converts the plant's state into the stack's messages and the hook's outputs back
# into the plant's inputs, independently of the hooks' conversions, so a convention error on either side
# shows as a failed flight. Each pil.json must show: status ok, the hook and the schedule it flew, every
# stack call counted, no MPC instant late, no soft-double symbol, flash <= 64 KiB and RAM <= 16 KiB (the image
# a stack links: its hook's over the core for a hook, the core's for core; the (15, 5) flight's at (15, 5)), a painted stack and every call's instructions within the
# limits below, and a position ISE within 1 % of the host's double run (flown with the same schedule).
# Usage: pil_hooks.sh QUADTRACK_BIN SOURCE_DIR FIRMWARE_BUILD_DIR SCRATCH. Exit 77 (skip) without the images
# (no toolchain), unless QUADTRACK_REQUIRE_ARM=1.
set -euo pipefail
bin=$1 src=$2 fw=$3 scratch=$4
py=/usr/bin/python3

# The limits: the issue's targets. Each stack call within 10,000 instructions (the tick's budget, with the
# MPC's step spread over the ticks); the painted stack within the 1,536 B a Crazyflie controller may take of
# its stabilizer task (every hook path here is held to it; the core's own path is shorter); flash and the ISE
# as the firmware's targets (docs/EMBEDDED.md).
MAX_EVERY_UPDATE_INSTRUCTIONS=10000
MAX_STACK_BYTES=1536
MAX_FLASH_BYTES=65536
MAX_RAM_BYTES=16384
MAX_POSITION_ISE_DIFFERENCE=0.01
SATURATED_TILT_RAD=0.12

if [ ! -f "$fw/qt_pil_an386.elf" ] || [ ! -f "$fw/qt_crazyflie_f405.elf" ] || [ ! -f "$fw/qt_px4_f405.elf" ] || ! command -v qemu-system-arm > /dev/null; then
  if [ "${QUADTRACK_REQUIRE_ARM:-0}" = 1 ]; then echo "pil_hooks: no PIL image in $fw or no qemu-system-arm" >&2; exit 1; fi
  echo "pil_hooks: no PIL image or QEMU: skipped"
  exit 77
fi
# The (15, 5) images, as scripts/pil.sh builds them.
fw15="$fw-n15-u5"
cmake -S "$src/firmware" -B "$fw15" -DCMAKE_TOOLCHAIN_FILE="$src/firmware/cmake/arm-none-eabi.cmake" -DQT_CORE_N2=15 \
  -DQT_CORE_NU=5 > /dev/null
cmake --build "$fw15" -j2 > /dev/null
rm -rf "$scratch" && mkdir -p "$scratch/tmp"
export TMPDIR="$scratch/tmp"  # the sessions' private folders, apart from other flights' on this machine
spread=(--set controller.outer.schedule=spread)
saturated=(--set controller.outer.tilt_handling=constrained --set controller.outer.max_tilt_rad=$SATURATED_TILT_RAD)
long=(--set controller.outer.feedforward_lead_s=0.25 --set controller.outer.horizon_N2=15 --set controller.outer.control_horizon_Nu=5)
fly() {  # fly NAME HOOK IMAGES_DIR SIZES_IMAGE [pil options...]
  local name=$1 hook=$2 dir=$3 sizes=$4
  shift 4
  "$bin" pil "$src/scenarios/rotor_helix.yaml" --set duration_s=2 "${spread[@]}" --hook "$hook" "$@" --out "$scratch/$name" \
    --firmware "$dir/qt_pil_an386.elf" --core-image "$dir/$sizes" > /dev/null
}
fly core core "$fw" qt_core_f405.elf "${saturated[@]}"
fly crazyflie crazyflie "$fw" qt_crazyflie_f405.elf --cf-output force_torque "${saturated[@]}"
fly crazyflie_force crazyflie "$fw" qt_crazyflie_f405.elf --cf-output force "${saturated[@]}"
fly crazyflie_force_n15 crazyflie "$fw15" qt_crazyflie_f405.elf --cf-output force "${saturated[@]}" "${long[@]}"
fly px4 px4 "$fw" qt_px4_f405.elf --px4-rates 2000,250,250 --px4-jitter-us 50 --set simulation.dt_s=0.0005 "${saturated[@]}"
"$py" - "$scratch" "$MAX_EVERY_UPDATE_INSTRUCTIONS" "$MAX_STACK_BYTES" "$MAX_FLASH_BYTES" "$MAX_POSITION_ISE_DIFFERENCE" \
  "$SATURATED_TILT_RAD" "$MAX_RAM_BYTES" <<'PY'
import csv, json, math, os, sys
scratch, max_every, max_stack, max_flash, max_ise = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
tilt_limit, max_ram = float(sys.argv[6]), int(sys.argv[7])
failed = []
flights = (("core", "core", True, 6), ("crazyflie", "crazyflie", True, 6), ("crazyflie_force", "crazyflie", True, 6),
           ("crazyflie_force_n15", "crazyflie", True, 15), ("px4", "px4", True, 6))
for name, hook, saturated, n2 in flights:
    j = json.load(open(os.path.join(scratch, name, "pil.json")))
    def need(ok, what):
        if not ok:
            failed.append(f"{name}: {what}")
    ins = j["instructions"]
    every, inner = ins["every_update"], ins["inner"]
    mpc = ins["mpc_constrained"] if saturated else ins["mpc"]
    need(j["status"] == "ok", f"status {j['status']} ({j['status_reason']})")
    need(j["hook"] == hook, f"hook {j['hook']}, expected {hook}")
    need(j["schedule"] == "spread", f"schedule {j['schedule']}, expected spread")
    # The double run it is compared with had the information the stack's setpoint carries, as the hook had.
    need(j["comparator_reference"] == ("full_preview" if hook == "core" else "setpoint_carried"),
         f"the comparator flew {j['comparator_reference']}")
    need(j["horizon_N2"] == n2, f"N2 {j['horizon_N2']}, expected {n2}")
    need(j["tilt_handling"] == ("constrained" if saturated else "clamp"), f"tilt handling {j['tilt_handling']}")
    need(j["soft_double_symbols"] == [], f"soft-double helpers linked: {j['soft_double_symbols']}")
    # Every inner update is called, so each step ends before its instant (the QP's iteration limit is set
    # from the period for that).
    need(j["outer_late_updates"] == 0, f"{j['outer_late_updates']} MPC instants flew the fallback")
    # 2 s from t = 0 to 2 inclusive: 2,001 calls at 1 kHz (stabilizer ticks 1..2001, or the core's
    # updates), 4,001 gyro samples at 2 kHz; the core runs at one call per 1 ms inner period: 2,001 (PX4:
    # the last period may end after the flight, its sample's jitter early), and the MPC at 21 of them
    # (one per 0.1 s period; PX4's last one again may fall after the flight).
    calls = 4001 if hook == "px4" else 2001
    need(every is not None and every["updates"] == calls, f"{every and every['updates']} stack calls counted, expected {calls}")
    need(mpc is not None and mpc["updates"] in ((20, 21) if hook == "px4" else (21,)), f"{mpc and mpc['updates']} MPC instants, expected 21")
    ran = (inner["updates"] if inner else 0) + (mpc["updates"] if mpc else 0)
    need(ran in ((2000, 2001) if hook == "px4" else (2001,)), f"{ran} calls ran the core, expected one per 1 ms period")
    need(0 < every["p50"] <= every["p99"] <= every["max"], "every_update counts out of order")
    need(every["max"] <= max_every, f"a stack call took {every['max']} instructions, more than {max_every}")
    # Spread, the calls between the instants carry the step's work: their p99 is above the inner law's
    # p50 (a count that cannot see the work fails here).
    need(inner["p99"] > inner["p50"], "the inner updates' p99 is their p50: the counts cannot see the spread step's work")
    need(0 < j["flash_bytes"] <= max_flash, f"flash {j['flash_bytes']} B, more than {max_flash}")
    need(0 < j["ram_bytes"] <= max_ram, f"RAM {j['ram_bytes']} B without the stack, more than {max_ram}")
    need(0 < j["stack_bytes"] <= max_stack, f"painted stack {j['stack_bytes']} B, more than {max_stack}")
    need(j["position_ise_difference"] <= max_ise,
         f"position ISE {j['ise_firmware']['position']:.6g} differs by {j['position_ise_difference']:.3%} from the host's double run "
         f"{j['ise_host']['position']:.6g}")
    peak = 0.0
    if saturated:
        # The QP's moves on the polygon: the attitude reference's tilt reaches 90 % of the polygon's
        # inradius (the 16 faces' cos(π/16) of the limit; the prefilter between the MPC and the log keeps it
        # a little below the move itself).
        with open(os.path.join(scratch, name, "trajectory.csv")) as f:
            for row in csv.DictReader(f):
                peak = max(peak, math.acos(max(-1.0, min(1.0, math.cos(float(row["phi_ref"])) * math.cos(float(row["theta_ref"]))))))
        need(peak >= 0.9 * tilt_limit * math.cos(math.pi / 16), f"the tilt reference peaked at {peak:.4f} rad: the QP's moves never sat on the polygon")
    print(f"pil_hooks: {name}: every call p50 {every['p50']} p99 {every['p99']} max {every['max']}; inner p99 {inner['p99']}; "
          f"the MPC instants p99 {mpc['p99']} max {mpc['max']}; stack {j['stack_bytes']} B; flash {j['flash_bytes']} B; RAM {j['ram_bytes']} B; "
          f"position ISE {j['ise_firmware']['position']:.6g} vs host {j['ise_host']['position']:.6g} ({j['position_ise_difference']:.2e})"
          + (f"; peak tilt reference {peak:.4f} rad" if saturated else ""))
if failed:
    sys.exit("pil_hooks: " + "; ".join(failed))
PY
rm -rf "$scratch"
