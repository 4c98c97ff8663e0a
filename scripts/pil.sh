#!/usr/bin/env bash
# Processor-in-the-loop: flies a scenario of the paper's cascade with the firmware core running on QEMU's
# mps2-an386 (a Cortex-M4 with FPU) and the plant on this machine (docs/EMBEDDED.md): through the core's C
# interface (--hook core, the default: an exchange every control period), or behind a flight stack's hook as
# the stack calls it (--hook crazyflie: a 1 kHz stabilizer tick, --cf-output force_torque|force; --hook px4:
# one call per gyro sample, --px4-rates GYRO,ATTITUDE,POSITION). Installs what is missing (the arm-none-eabi
# toolchain, newlib, qemu-system-arm), builds the quadtrack binary and the firmware images for the scenario's
# MPC horizons (build/firmware for N2 = 6, Nu = 3; build/firmware-nN2-uNU for another supported pair), then
# runs `quadtrack pil`, which writes DIR/pil.json beside a run's trajectory.csv, metrics.json and scenario.yaml.
# Usage: scripts/pil.sh SCENARIO [--set KEY=VALUE]... --out DIR [--hook core|crazyflie|px4] [quadtrack pil options]
set -euo pipefail
if [ $# -eq 0 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'
  [ $# -eq 0 ] && exit 2 || exit 0
fi
root=$(cd "$(dirname "$0")/.." && pwd)
QUADTRACK_FIRMWARE_PACKAGES=1 bash "$root/scripts/setup.sh" quadtrack
# The scenario and its --set options, for its horizons; the hook, for the image the sizes are read from.
scenario=$1
sets=()
hook=core
args=("$@")
for ((i = 1; i < ${#args[@]}; i++)); do
  case "${args[$i]}" in
    --set) sets+=(--set "${args[$((i + 1))]}"); i=$((i + 1)) ;;
    --set=*) sets+=("${args[$i]}") ;;
    --hook) hook=${args[$((i + 1))]}; i=$((i + 1)) ;;
    --hook=*) hook=${args[$i]#--hook=} ;;
  esac
done
# A pair the core is not built for stops here, with quadtrack's refusal naming the keys and the supported pairs.
horizons=$("$root/build/bin/quadtrack" export "$scenario" "${sets[@]}" --print-horizons)
read -r n2 nu <<< "$horizons"
fw="$root/build/firmware"
[ "$n2 $nu" = "6 3" ] || fw="$root/build/firmware-n$n2-u$nu"
cmake -S "$root/firmware" -B "$fw" -DCMAKE_TOOLCHAIN_FILE="$root/firmware/cmake/arm-none-eabi.cmake" \
  -DQT_CORE_N2="$n2" -DQT_CORE_NU="$nu" > /dev/null
cmake --build "$fw" -j"$(nproc)" > /dev/null
# The sizes from what a stack links: the core alone, or its hook over the core (one hook: a stack links one).
sizes="$fw/qt_core_f405.elf"
[ "$hook" = core ] || sizes="$fw/qt_${hook}_f405.elf"
exec "$root/build/bin/quadtrack" pil "$@" --firmware "$fw/qt_pil_an386.elf" --core-image "$sizes"
