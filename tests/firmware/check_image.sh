#!/usr/bin/env bash
# Cross-builds the firmware core for the Cortex-M4F and reads what was linked:
#   * no soft-double helper (__aeabi_d*): every float operation runs on the FPU in single precision;
#   * no heap, no exception machinery (malloc, __cxa_throw, _Unwind_*);
#   * flash (text + rodata + data image) <= 64 KiB and RAM (data + bss, the stack apart) <= 16 KiB, for the
#     core's image and for each hook's (qt_crazyflie_f405.elf, qt_px4_f405.elf: one hook over the core, as a
#     stack links it, holding its hook's only; the image with both, qt_hooks_f405.elf, for its flash and symbols).
# A control object that does use double is checked the same way first, so the symbol test can fail.
# Usage: check_image.sh SOURCE_DIR BUILD_DIR. Exit 77 (skip) without the toolchain, unless
# QUADTRACK_REQUIRE_ARM=1 (CI, as root), when its absence is a failure.
set -euo pipefail
src=$1 out=$2
if ! command -v arm-none-eabi-g++ > /dev/null; then
  if [ "${QUADTRACK_REQUIRE_ARM:-0}" = 1 ]; then
    echo "check_image: arm-none-eabi-g++ not found (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib)" >&2
    exit 1
  fi
  echo "check_image: no arm-none-eabi toolchain: skipped"
  exit 77
fi
flags=(-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -O2)
mkdir -p "$out"
# The control: one double multiply must bring __aeabi_dmul, or the check below proves nothing.
printf 'double f(double a, double b) { return a * b; }\n' > "$out/control.c"
arm-none-eabi-gcc "${flags[@]}" -c "$out/control.c" -o "$out/control.o"
if ! arm-none-eabi-nm "$out/control.o" | grep -q ' __aeabi_dmul'; then
  echo "check_image: the control object shows no __aeabi_dmul: the symbol check cannot see soft doubles" >&2
  exit 1
fi
cmake -S "$src/firmware" -B "$out" -DCMAKE_TOOLCHAIN_FILE="$src/firmware/cmake/arm-none-eabi.cmake" > "$out/configure.log"
cmake --build "$out" > "$out/build.log" || { cat "$out/build.log" >&2; exit 1; }
elf="$out/qt_core_f405.elf"
bad=$(arm-none-eabi-nm "$elf" "$out/qt_pil_an386.elf" "$out/qt_inner_bench_an386.elf" "$out/qt_hooks_f405.elf" \
  "$out/qt_crazyflie_f405.elf" "$out/qt_px4_f405.elf" | awk '{print $NF}' | grep -E '^(__aeabi_d|__aeabi_[fil]2d|__aeabi_d2|malloc$|_malloc_r$|__cxa_throw$|_Unwind_)' || true)
if [ -n "$bad" ]; then
  echo "check_image: $elf links what the core must not:" >&2
  echo "$bad" >&2
  exit 1
fi
read -r flash ram < <(arm-none-eabi-size -A "$elf" | awk '
  $1 == ".isr_vector" || $1 == ".text" || $1 == ".qt_params" || $1 == ".ARM.exidx" || $1 == ".init_array" || $1 == ".data" { flash += $2 }
  $1 == ".data" || $1 == ".bss" { ram += $2 }
  END { print flash + 0, ram + 0 }')
# The hooks' image must hold both hooks' entry points (the linker's garbage collection must not have dropped
# what the symbol check above is meant to see).
hook_symbols=$(arm-none-eabi-nm "$out/qt_hooks_f405.elf" | awk '$2 == "T" { print $3 }')
for f in qt_cf_update qt_cf_init qt_px4_update qt_px4_init qt_hook_euler_rates; do
  grep -qx "$f" <<< "$hook_symbols" || { echo "check_image: qt_hooks_f405.elf lacks $f" >&2; exit 1; }
done
read -r hooks_flash < <(arm-none-eabi-size -A "$out/qt_hooks_f405.elf" | awk '
  $1 == ".isr_vector" || $1 == ".text" || $1 == ".qt_params" || $1 == ".ARM.exidx" || $1 == ".init_array" || $1 == ".data" { flash += $2 }
  END { print flash + 0 }')
echo "check_image: qt_hooks_f405.elf (both hooks over the core): flash $hooks_flash bytes (limit 65536)"
[ "$hooks_flash" -le 65536 ] || { echo "check_image: the hooks' image's flash $hooks_flash > 64 KiB" >&2; exit 1; }
# Each hook's own image: its entry points, none of the other hook's (or its sizes would be both hooks'), and
# the flash and RAM a stack that links it gets.
for hook in crazyflie px4; do
  image="$out/qt_${hook}_f405.elf"
  symbols=$(arm-none-eabi-nm "$image" | awk '$2 == "T" { print $3 }')
  if [ "$hook" = crazyflie ]; then own=(qt_cf_init qt_cf_update) other=(qt_px4_init qt_px4_update)
  else own=(qt_px4_init qt_px4_update) other=(qt_cf_init qt_cf_update); fi
  for f in "${own[@]}"; do grep -qx "$f" <<< "$symbols" || { echo "check_image: $image lacks $f" >&2; exit 1; }; done
  for f in "${other[@]}"; do ! grep -qx "$f" <<< "$symbols" || { echo "check_image: $image links the other hook's $f" >&2; exit 1; }; done
  read -r hook_flash hook_ram < <(arm-none-eabi-size -A "$image" | awk '
    $1 == ".isr_vector" || $1 == ".text" || $1 == ".qt_params" || $1 == ".ARM.exidx" || $1 == ".init_array" || $1 == ".data" { flash += $2 }
    $1 == ".data" || $1 == ".bss" { ram += $2 }
    END { print flash + 0, ram + 0 }')
  echo "check_image: $image (the $hook hook over the core): flash $hook_flash bytes (limit 65536), RAM $hook_ram bytes without the stack (limit 16384)"
  [ "$hook_flash" -le 65536 ] || { echo "check_image: $image: flash $hook_flash > 64 KiB" >&2; exit 1; }
  [ "$hook_ram" -le 16384 ] || { echo "check_image: $image: RAM $hook_ram > 16 KiB" >&2; exit 1; }
done
echo "check_image: $elf: flash $flash bytes (limit 65536), RAM $ram bytes without the stack (limit 16384); no soft-double, heap or exception symbols"
[ "$flash" -le 65536 ] || { echo "check_image: flash $flash > 64 KiB" >&2; exit 1; }
[ "$ram" -le 16384 ] || { echo "check_image: RAM $ram > 16 KiB" >&2; exit 1; }

# The inner update's instructions under QEMU's mps2-an386 (a Cortex-M4 with FPU), -icount shift=0.
if ! command -v qemu-system-arm > /dev/null; then
  if [ "${QUADTRACK_REQUIRE_ARM:-0}" = 1 ]; then echo "check_image: qemu-system-arm not found" >&2; exit 1; fi
  echo "check_image: no qemu-system-arm: the instruction count is skipped"
  exit 0
fi
# QEMU writes the semihosted text (SYS_WRITE0) to its stderr.
timeout 120 qemu-system-arm -machine mps2-an386 -nographic -monitor none -serial none -icount shift=0 \
  -semihosting-config enable=on,target=native -kernel "$out/qt_inner_bench_an386.elf" > /dev/null 2> "$out/inner_bench.txt"
per_tick=$(awk '$1 == "calibration" { printf "%.3f", $2 / $3 }' "$out/inner_bench.txt")
awk '$1 == "inner" { print $2 }' "$out/inner_bench.txt" | sort -n > "$out/inner_ticks.txt"
awk -v per_tick="$per_tick" '
  { n++; v[n] = $1 }
  END {
    # 40 instructions a tick: SysTick runs on the 25 MHz processor clock, one instruction per virtual ns.
    if (per_tick < 39.5 || per_tick > 40.5) { print "check_image: calibration " per_tick " instructions a tick, expected 40" > "/dev/stderr"; exit 1 }
    if (n != 200) { print "check_image: " n " updates measured, expected 200" > "/dev/stderr"; exit 1 }
    i50 = int(0.50 * n + 0.5); i99 = int(0.99 * n + 0.5)
    printf "check_image: inner update under QEMU mps2-an386: p50 %d, p99 %d, max %d instructions (+-40: one SysTick tick; target p99 <= 5000)\n", v[i50] * per_tick, v[i99] * per_tick, v[n] * per_tick
  }' "$out/inner_ticks.txt"
