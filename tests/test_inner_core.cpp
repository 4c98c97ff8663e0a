// The firmware-grade inner law (firmware/core/include/qt_core/inner.hpp): in double it is the
// underactuated H∞ law the simulator flies; in float it stays within its rounding budget.
#include <gtest/gtest.h>

#include <random>

#include <qt_core/inner.hpp>

#include "control/underactuated_hinf.hpp"

namespace quadtrack {
namespace {

/// The core's numbers from the host's double design, as `quadtrack export` will write them.
qt_core::InnerGains<double> core_gains(const UnderactuatedHinf& law, const VehicleParams& nominal) {
  const HinfDesign& d = law.design();
  qt_core::InnerGains<double> g;
  g.T1 = d.T1, g.T2 = d.T2, g.T3 = d.T3, g.T1_inverse = d.T1.inverse();
  g.P1 = d.S1.transpose() + d.T1, g.P2 = d.S2.transpose() + d.T2, g.P3 = d.S3.transpose() + d.T3;
  g.R_inverse = d.R_inverse;
  g.mass_kg = nominal.mass_kg, g.gravity_mps2 = nominal.gravity_mps2, g.inertia_kgm2 = nominal.inertia_kgm2;
  return g;
}

struct Draw {
  VehicleState s;
  ActiveReference r;
  std::array<bool, 4> saturated{};
};

/// States and references across the paper's envelope: tilts to 0.6 rad, rates to 2 rad/s, errors to 1 m.
Draw draw(std::mt19937_64& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Draw d;
  d.s.position_m = Vector3d(u(gen), u(gen), 2 + u(gen));
  d.s.velocity_mps = Vector3d(u(gen), u(gen), u(gen));
  d.s.euler_rad = Vector3d(0.6 * u(gen), 0.6 * u(gen), 3.0 * u(gen));
  d.s.euler_rate_radps = Vector3d(2 * u(gen), 2 * u(gen), 2 * u(gen));
  d.r.q = Vector4d(2 + u(gen), 0.3 * u(gen), 0.3 * u(gen), 3.0 * u(gen));
  d.r.q_dot = Vector4d(u(gen), u(gen), u(gen), u(gen));
  d.r.q_ddot = Vector4d(u(gen), u(gen), u(gen), u(gen));
  for (bool& b : d.saturated) b = u(gen) > 0.5;
  return d;
}

template <class S>
qt_core::Active<S> active_of(const VehicleState& s) {
  qt_core::Active<S> a;
  a.q << S(s.position_m.z()), s.euler_rad.cast<S>();
  a.q_dot << S(s.velocity_mps.z()), s.euler_rate_radps.cast<S>();
  return a;
}

template <class S>
qt_core::Active<S> active_of(const ActiveReference& r) {
  qt_core::Active<S> a;
  a.q = r.q.cast<S>(), a.q_dot = r.q_dot.cast<S>(), a.q_ddot = r.q_ddot.cast<S>();
  return a;
}

VehicleParams paper_vehicle() {
  VehicleParams p;  // Table 1: m 0.74 kg, J = diag(0.004, 0.004, 0.0084)
  p.mass_kg = 0.74;
  p.inertia_kgm2 = Vector3d(0.004, 0.004, 0.0084);
  return p;
}

InnerParams paper_inner() {
  InnerParams ip;  // the paper's weights, the defaults: ω1 = 0.1, ω2 = 3, ω3 = 9, ω_u = 1.5, γ = 3
  return ip;
}

// In double the core is the simulator's law: the same forces over 400 consecutive steps with random
// saturation flags (so the conditional integrals move alike). The two evaluate eq. 29 differently (the
// general partitioned form against its closed form), so they agree to rounding, not bit for bit: 1e-9
// relative to the forces' size (about 7 N and 0.01-1 N·m) is some 10⁶ ulps of room for the regrouping.
TEST(InnerCore, DoubleIsTheUnderactuatedLaw) {
  const VehicleParams nominal = paper_vehicle();
  UnderactuatedHinf host(nominal, paper_inner());
  qt_core::InnerLaw<double> core(core_gains(host, nominal));
  std::mt19937_64 gen(33);
  const double dt = 1e-3;
  for (int k = 0; k < 400; ++k) {
    const Draw d = draw(gen);
    const InnerOutput h = host.update(d.s, d.r, dt, d.saturated);
    const bool sat[4] = {d.saturated[0], d.saturated[1], d.saturated[2], d.saturated[3]};
    const qt_core::InnerCommand<double> c = core.update(active_of<double>(d.s), active_of<double>(d.r), dt, sat);
    const double scale = 1.0 + h.gamma_a.cwiseAbs().maxCoeff();
    EXPECT_NEAR(c.thrust_n, h.gamma_a[0], 1e-9 * scale) << k;
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(c.torque[i], h.gamma_a[1 + i], 1e-9 * scale) << k << " " << i;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(core.integral()[i], host.error_integral()[i], 1e-12) << k;
  }
}

// In float the law loses what float32 rounding loses: each entry is a short sum of products (the design's
// blocks, sizes up to about 10²) carried at float's 6e-8 relative precision, so the forces differ from
// double by some 1e-6 of their size. 10⁴ draws across the envelope show 2.5e-6 (printed); the bound,
// 1e-5 of the forces' size, leaves a factor of 4. docs/EMBEDDED.md will carry this into the ISE budget.
TEST(InnerCore, FloatStaysWithinItsRoundingBudget) {
  const VehicleParams nominal = paper_vehicle();
  UnderactuatedHinf host(nominal, paper_inner());
  const qt_core::InnerGains<double> g = core_gains(host, nominal);
  std::mt19937_64 gen(34);
  double worst = 0.0;
  for (int k = 0; k < 10000; ++k) {
    const Draw d = draw(gen);
    qt_core::InnerLaw<double> cd(g);
    qt_core::InnerLaw<float> cf(g.cast<float>());
    const bool sat[4] = {false, false, false, false};
    const auto a = cd.update(active_of<double>(d.s), active_of<double>(d.r), 1e-3, sat);
    const auto b = cf.update(active_of<float>(d.s), active_of<float>(d.r), 1e-3f, sat);
    const double scale = 1.0 + std::abs(a.thrust_n) + a.torque.cwiseAbs().maxCoeff();
    worst = std::max(worst, std::abs(b.thrust_n - a.thrust_n) / scale);
    for (int i = 0; i < 3; ++i) worst = std::max(worst, std::abs(b.torque[i] - a.torque[i]) / scale);
  }
  std::cout << "float32 inner law, largest error relative to the forces' size over 10^4 draws: " << worst << "\n";
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(worst, 0.0);  // float does round: a bound met by double arithmetic would test nothing
}

}  // namespace
}  // namespace quadtrack
