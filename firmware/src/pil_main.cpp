// Processor-in-the-loop image for QEMU's mps2-an386 (a Cortex-M4 with FPU): the firmware core in float32
// on the emulated processor, the plant on the host. Each control period the host sends the estimate and
// the setpoint and receives the command, over two named pipes the image opens through semihosting
// (SYS_OPEN, SYS_READ, SYS_WRITE): qt_pil_in (host → image) and qt_pil_out (image → host), in QEMU's
// working directory. Messages are little-endian words (tools and the host side: apps/quadtrack/pil.cpp):
//
//   request  magic 'QTPR', type, sequence, payload bytes, payload
//   reply    magic 'QTPA', type, sequence, payload bytes, payload
//   types    1 init (payload: the blob; reply: qt_core_init's code, SysTick calibration: instructions, ticks)
//            2 reset (qt_estimate; reply: code)
//            3 update (qt_estimate, qt_setpoint, int64 t_us, allocation flags of the last command;
//              reply: code, qt_command, SysTick ticks spent in qt_core_update)
//            4 finish (reply: stack bytes used, found by painting; the stack's size)
//            5 hook init (uint32 hook: 1 Crazyflie, 2 PX4; uint32 the Crazyflie's output mode, qt_cf_output;
//              the blob; reply: qt_cf_init's or qt_px4_init's code, SysTick calibration as for type 1)
//            6 Crazyflie stabilizer tick (qt_cf_setpoint_t, qt_cf_sensors_t, qt_cf_state_t, uint32 tick;
//              reply: qt_cf_update's result, qt_cf_control_t, the hook's last qt_command, SysTick ticks)
//            7 PX4 gyro sample (qt_px4_local_position, qt_px4_attitude, qt_px4_angular_velocity,
//              qt_px4_trajectory_setpoint, uint32 allocator status: bit 3 set when a control_allocator_status
//              arrived with this sample, bits 0-2 its thrust, roll/pitch and yaw flags; reply:
//              qt_px4_update's result, the thrust and torque setpoints, the hook's last qt_command, SysTick
//              ticks of the whole sample: the allocator status, when one came, and the update)
//
// Types 6 and 7 call the hook as the flight stack does (firmware/hooks/), on every tick or sample, whether
// it runs the core or not; the hook's qt_command goes back for the host's log and flags only, the plant is
// driven from the hook's outputs in the stack's units.
//
// The SysTick counter (the 25 MHz processor clock) is read around qt_core_update; under -icount shift=0
// QEMU executes one instruction per virtual nanosecond, so a tick is 40 instructions, which the
// calibration loop measures at init. Instructions, not cycles: QEMU models no pipeline or wait states.
#include <stdint.h>
#include <string.h>

#include <qt_core.h>

#include "crazyflie/qt_crazyflie.h"
#include "px4/qt_px4.h"

#include "semihost.hpp"

extern "C" uint32_t _sstack, _estack;

namespace {

constexpr uint32_t kRequest = 0x52505451u;  // "QTPR"
constexpr uint32_t kReply = 0x41505451u;    // "QTPA"
constexpr uint32_t kPaint = 0xC0FFEE11u;

volatile uint32_t& SYST_CSR = *reinterpret_cast<volatile uint32_t*>(0xE000E010);
volatile uint32_t& SYST_RVR = *reinterpret_cast<volatile uint32_t*>(0xE000E014);
volatile uint32_t& SYST_CVR = *reinterpret_cast<volatile uint32_t*>(0xE000E018);
inline uint32_t ticks() { return SYST_CVR; }

__attribute__((noinline)) void spin(uint32_t n) { __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc"); }

qt_core_t core;
qt_cf_hook_t cf_hook;
qt_px4_hook_t px4_hook;
uint8_t buffer[8192];  // the largest request: a blob and the hook init's 8 bytes
int in_handle = -1, out_handle = -1;

int open_file(const char* name, uint32_t mode) {
  const uint32_t block[3] = {reinterpret_cast<uint32_t>(name), mode, static_cast<uint32_t>(strlen(name))};
  return qt_fw::semihost(0x01, block);  // SYS_OPEN
}

void read_all(void* to, uint32_t n) {
  uint8_t* p = static_cast<uint8_t*>(to);
  while (n > 0) {
    const uint32_t block[3] = {static_cast<uint32_t>(in_handle), reinterpret_cast<uint32_t>(p), n};
    const uint32_t left = static_cast<uint32_t>(qt_fw::semihost(0x06, block));  // SYS_READ: bytes not read
    if (left >= n) qt_fw::exit(3);  // end of file: the host has gone
    p += n - left;
    n = left;
  }
}

void write_all(const void* from, uint32_t n) {
  const uint32_t block[3] = {static_cast<uint32_t>(out_handle), reinterpret_cast<uint32_t>(from), n};
  if (qt_fw::semihost(0x05, block) != 0) qt_fw::exit(4);  // SYS_WRITE: bytes not written
}

/// The SysTick ticks of a loop of kCalibrationInstructions instructions (two a turn: subs, bne).
constexpr uint32_t kCalibrationInstructions = 400000;
uint32_t calibrate() {
  const uint32_t t0 = ticks();
  spin(kCalibrationInstructions / 2);
  const uint32_t t1 = ticks();
  return (t0 - t1) & 0x00FFFFFFu;
}

void reply(uint32_t type, uint32_t sequence, const void* payload, uint32_t n) {
  const uint32_t head[4] = {kReply, type, sequence, n};
  memcpy(buffer, head, 16);
  memcpy(buffer + 16, payload, n);
  write_all(buffer, 16 + n);
}

/// Paints the stack below the current frame (less a margin for this function's own) with kPaint.
__attribute__((noinline)) void paint_stack() {
  uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* w = &_sstack; w < sp - 16; ++w) *w = kPaint;
}

/// The deepest the stack has been: from its bottom, the first word no longer painted.
uint32_t stack_used() {
  const uint32_t* w = &_sstack;
  while (w < &_estack && *w == kPaint) ++w;
  return static_cast<uint32_t>(reinterpret_cast<const uint8_t*>(&_estack) - reinterpret_cast<const uint8_t*>(w));
}

}  // namespace

// The harness's own messages and replies are static, not main's locals: the painted stack is then the called
// path's (the core's, or a hook's as the stack calls it) and main's small frame, not the harness's buffers.
int main() {
  paint_stack();
  SYST_RVR = 0x00FFFFFF;
  SYST_CVR = 0;
  SYST_CSR = 0x5;  // enable, processor clock, no interrupt
  in_handle = open_file("qt_pil_in", 1);    // "rb"
  out_handle = open_file("qt_pil_out", 5);  // "wb"
  if (in_handle < 0 || out_handle < 0) qt_fw::exit(2);
  for (;;) {
    uint32_t head[4];
    read_all(head, 16);
    if (head[0] != kRequest || head[3] > sizeof buffer) qt_fw::exit(5);
    read_all(buffer, head[3]);
    switch (head[1]) {
      case 1: {
        const int32_t code = qt_core_init(&core, buffer, head[3]);
        const uint32_t out[3] = {static_cast<uint32_t>(code), kCalibrationInstructions, calibrate()};
        reply(1, head[2], out, sizeof out);
        break;
      }
      case 2: {
        if (head[3] != sizeof(qt_estimate)) qt_fw::exit(6);
        static qt_estimate e;
        memcpy(&e, buffer, sizeof e);
        const int32_t code = qt_core_reset(&core, &e);
        reply(2, head[2], &code, 4);
        break;
      }
      case 3: {
        if (head[3] != sizeof(qt_estimate) + sizeof(qt_setpoint) + 12) qt_fw::exit(6);
        static qt_estimate e;
        static qt_setpoint s;
        int64_t t_us;
        uint32_t allocation;
        memcpy(&e, buffer, sizeof e);
        memcpy(&s, buffer + sizeof e, sizeof s);
        memcpy(&t_us, buffer + sizeof e + sizeof s, 8);
        memcpy(&allocation, buffer + sizeof e + sizeof s + 8, 4);
        qt_core_allocation_result(&core, allocation);
        static qt_command c;
        c = qt_command{};
        const uint32_t t0 = ticks();
        const int32_t code = qt_core_update(&core, &e, &s, t_us, &c);
        const uint32_t t1 = ticks();
        static uint8_t out[4 + sizeof(qt_command) + 4];
        const uint32_t spent = (t0 - t1) & 0x00FFFFFFu;
        memcpy(out, &code, 4);
        memcpy(out + 4, &c, sizeof c);
        memcpy(out + 4 + sizeof c, &spent, 4);
        reply(3, head[2], out, sizeof out);
        break;
      }
      case 5: {
        if (head[3] < 8) qt_fw::exit(6);
        uint32_t hook, output;
        memcpy(&hook, buffer, 4);
        memcpy(&output, buffer + 4, 4);
        int32_t code = QT_CORE_BAD_VALUE;
        if (hook == 1) code = qt_cf_init(&cf_hook, buffer + 8, head[3] - 8, static_cast<int>(output));
        if (hook == 2) code = qt_px4_init(&px4_hook, buffer + 8, head[3] - 8, nullptr);
        const uint32_t out[3] = {static_cast<uint32_t>(code), kCalibrationInstructions, calibrate()};
        reply(5, head[2], out, sizeof out);
        break;
      }
      case 6: {
        constexpr uint32_t in_bytes = sizeof(qt_cf_setpoint_t) + sizeof(qt_cf_sensors_t) + sizeof(qt_cf_state_t) + 4;
        if (head[3] != in_bytes) qt_fw::exit(6);
        static qt_cf_setpoint_t sp;
        static qt_cf_sensors_t sensors;
        static qt_cf_state_t st;
        uint32_t tick;
        const uint8_t* p = buffer;
        memcpy(&sp, p, sizeof sp), p += sizeof sp;
        memcpy(&sensors, p, sizeof sensors), p += sizeof sensors;
        memcpy(&st, p, sizeof st), p += sizeof st;
        memcpy(&tick, p, 4);
        static qt_cf_control_t control;  // the firmware's control_t lives across ticks: a skipped tick keeps it
        const uint32_t t0 = ticks();
        const int32_t code = qt_cf_update(&cf_hook, &control, &sp, &sensors, &st, tick);
        const uint32_t t1 = ticks();
        const uint32_t spent = (t0 - t1) & 0x00FFFFFFu;
        static uint8_t out[4 + sizeof(qt_cf_control_t) + sizeof(qt_command) + 4];
        uint8_t* o = out;
        memcpy(o, &code, 4), o += 4;
        memcpy(o, &control, sizeof control), o += sizeof control;
        memcpy(o, &cf_hook.command, sizeof(qt_command)), o += sizeof(qt_command);
        memcpy(o, &spent, 4);
        reply(6, head[2], out, sizeof out);
        break;
      }
      case 7: {
        constexpr uint32_t in_bytes = sizeof(qt_px4_local_position) + sizeof(qt_px4_attitude) +
                                      sizeof(qt_px4_angular_velocity) + sizeof(qt_px4_trajectory_setpoint) + 4;
        if (head[3] != in_bytes) qt_fw::exit(6);
        static qt_px4_local_position lpos;
        static qt_px4_attitude att;
        static qt_px4_angular_velocity rate;
        static qt_px4_trajectory_setpoint traj;
        uint32_t status;
        const uint8_t* p = buffer;
        memcpy(&lpos, p, sizeof lpos), p += sizeof lpos;
        memcpy(&att, p, sizeof att), p += sizeof att;
        memcpy(&rate, p, sizeof rate), p += sizeof rate;
        memcpy(&traj, p, sizeof traj), p += sizeof traj;
        memcpy(&status, p, 4);
        static qt_px4_thrust_setpoint thrust;  // the last published: a sample that is not due writes nothing
        static qt_px4_torque_setpoint torque;
        const uint32_t t0 = ticks();
        if (status & 8u) qt_px4_allocator_status(&px4_hook, status & 1u, (status >> 1) & 1u, (status >> 2) & 1u);
        const int32_t code = qt_px4_update(&px4_hook, &lpos, &att, &rate, &traj, &thrust, &torque);
        const uint32_t t1 = ticks();
        const uint32_t spent = (t0 - t1) & 0x00FFFFFFu;
        static uint8_t out[4 + sizeof thrust + sizeof torque + sizeof(qt_command) + 4];
        uint8_t* o = out;
        memcpy(o, &code, 4), o += 4;
        memcpy(o, &thrust, sizeof thrust), o += sizeof thrust;
        memcpy(o, &torque, sizeof torque), o += sizeof torque;
        memcpy(o, &px4_hook.command, sizeof(qt_command)), o += sizeof(qt_command);
        memcpy(o, &spent, 4);
        reply(7, head[2], out, sizeof out);
        break;
      }
      case 4: {
        const uint32_t out[2] = {stack_used(), static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&_estack) -
                                                                     reinterpret_cast<uintptr_t>(&_sstack))};
        reply(4, head[2], out, sizeof out);
        qt_fw::exit(0);
      }
      default:
        qt_fw::exit(5);
    }
  }
}
