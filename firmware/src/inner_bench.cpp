// Counts the instructions of the inner law's update under QEMU (-icount shift=0: one instruction per
// nanosecond of virtual time) with the SysTick down-counter (the 25 MHz processor clock: 40 instructions a
// tick) read around each update, calibrated against a loop of known length. Prints "calibration
// <instructions> <ticks>", then one line per update, "inner <ticks>", and exits 0. Instructions, not
// cycles: QEMU models no pipeline, so the count is what a Cortex-M4 executes, not how long it takes.
#include <stdint.h>

#include <qt_core/inner.hpp>

#include "semihost.hpp"

namespace {

volatile uint32_t& SYST_CSR = *reinterpret_cast<volatile uint32_t*>(0xE000E010);
volatile uint32_t& SYST_RVR = *reinterpret_cast<volatile uint32_t*>(0xE000E014);
volatile uint32_t& SYST_CVR = *reinterpret_cast<volatile uint32_t*>(0xE000E018);

inline uint32_t ticks() { return SYST_CVR; }

// 2 instructions per iteration (subs, bne) and a few around: the calibration's known length.
__attribute__((noinline)) void spin(uint32_t n) {
  __asm__ volatile("1: subs %0, %0, #1\n bne 1b" : "+r"(n) : : "cc");
}

}  // namespace

int main() {
  SYST_RVR = 0x00FFFFFF;
  SYST_CVR = 0;
  SYST_CSR = 0x5;  // enable, processor clock, no interrupt
  // Calibration: instructions per SysTick tick.
  const uint32_t n = 200000;
  uint32_t t0 = ticks();
  spin(n);
  uint32_t t1 = ticks();
  const uint32_t cal_ticks = (t0 - t1) & 0x00FFFFFF;
  qt_fw::write("calibration ");
  qt_fw::write_uint(2 * n);
  qt_fw::write(" ");
  qt_fw::write_uint(cal_ticks);
  qt_fw::write("\n");

  // A stand-in design (identity blocks) until the host's parameter blob arrives: the law has no branch on
  // its gains' values, so the count is the update's; remainderf and the saturation test do branch on data.
  qt_core::InnerGains<float> g;
  g.T1 = g.T2 = g.T3 = g.P1 = g.P2 = g.P3 = g.R_inverse = qt_core::Mat4<float>::Identity();
  g.T1_inverse = qt_core::Mat4<float>::Identity();
  g.mass_kg = 0.74f, g.gravity_mps2 = 9.81f;
  g.inertia_kgm2 = qt_core::Vec3<float>(0.004f, 0.004f, 0.0084f);
  qt_core::InnerLaw<float> law(g);
  const bool saturated[4] = {false, false, true, false};
  uint32_t seed = 12345u;
  auto unit = [&]() {  // a uniform draw in [-1, 1) (LCG), for states across the envelope
    seed = seed * 1664525u + 1013904223u;
    return static_cast<float>(static_cast<int32_t>(seed)) * (1.0f / 2147483648.0f);
  };
  volatile float sink = 0.0f;
  for (int k = 0; k < 200; ++k) {
    qt_core::Active<float> x, r;
    for (int i = 0; i < 4; ++i) {
      x.q[i] = (i == 3 ? 3.0f : 0.6f) * unit(), x.q_dot[i] = 2.0f * unit();
      r.q[i] = (i == 3 ? 3.0f : 0.3f) * unit(), r.q_dot[i] = unit(), r.q_ddot[i] = unit();
    }
    t0 = ticks();
    const qt_core::InnerCommand<float> c = law.update(x, r, 1e-3f, saturated);
    t1 = ticks();
    sink = c.thrust_n + c.torque.sum();
    qt_fw::write("inner ");
    qt_fw::write_uint((t0 - t1) & 0x00FFFFFF);
    qt_fw::write("\n");
  }
  (void)sink;
  qt_fw::exit(0);
}
