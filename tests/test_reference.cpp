// References: analytic derivatives against finite differences, and the paper's formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "trajectory/reference.hpp"
#include "control/virtual_vehicle.hpp"
#include "sim/sampler.hpp"

namespace quadtrack {
namespace {

std::vector<ReferenceParams> every_type() {
  std::vector<ReferenceParams> v;
  ReferenceParams h;
  h.type = ReferenceType::helix;
  h.center_m = Eigen::Vector2d(0.1, -0.2);
  h.radius_m = 0.5;
  h.angular_rate_radps = 0.5;
  h.phase_rad = 0.3;
  h.z0_m = 1;
  h.climb_rate_mps = 0.1;
  v.push_back(h);
  ReferenceParams c;
  c.type = ReferenceType::circle3d;
  c.radius_m = 0.5;
  c.angular_rate_radps = std::numbers::pi / 20;
  c.z0_m = 3;
  c.z_amplitude_m = 2;
  v.push_back(c);
  ReferenceParams l;
  l.type = ReferenceType::lemniscate;
  l.center3_m = Eigen::Vector3d(0, 0, 1.5);
  l.amplitude_m = Eigen::Vector2d(1.0, 0.5);
  l.angular_rate_radps = 0.4;
  v.push_back(l);
  ReferenceParams o;
  o.type = ReferenceType::hover;
  o.position_m = Eigen::Vector3d(1, 2, 3);
  v.push_back(o);
  ReferenceParams w;
  w.type = ReferenceType::waypoints;
  w.points = {{0, {0, 0, 1}}, {3, {1, 0, 1.5}}, {5, {1, 1, 2}}, {9, {0, 0.5, 1}}};
  v.push_back(w);
  return v;
}

TEST(Reference, EveryTypeHasConsistentAnalyticDerivatives) {
  for (const ReferenceParams& p : every_type()) {
    const auto ref = make_reference(p);
    for (double t : {0.37, 1.9, 4.2, 6.6, 8.1}) {
      const double h = 1e-5;
      const ReferenceSample a = ref->sample(t - h), b = ref->sample(t + h), r = ref->sample(t);
      for (int d = 0; d < 4; ++d) {
        const Eigen::Vector3d fd = (b.position[d] - a.position[d]) / (2 * h);
        // Central difference: O(h²)·|x^(d+3)| ≈ 1e-10 plus rounding ≈ 1e-16·|x^(d)|/h; derivatives of
        // the waypoint spline reach ~10 m/s⁴, hence the scaled tolerance.
        const double tol = 1e-7 * (1.0 + r.position[d + 1].norm() + a.position[d].norm());
        EXPECT_LT((fd - r.position[d + 1]).norm(), tol) << to_string(p.type) << " t=" << t << " d=" << d;
      }
    }
  }
}

TEST(Reference, YawSwingOnEveryTypeHasTheAnalyticDerivatives) {
  // GIVEN every type with RotorPy's yaw swing (±0.4π at 2.5 rad/s) on a constant yaw
  for (ReferenceParams p : every_type()) {
    p.yaw_rad = 0.3;
    p.yaw_swing_rad = 0.4 * std::numbers::pi;
    p.yaw_swing_rate_radps = 2.5;
    const auto ref = make_reference(p);
    const auto plain = make_reference([&] { ReferenceParams q = p; q.yaw_swing_rad = 0; return q; }());
    for (double t : {0.37, 1.9, 4.2, 6.6, 8.1}) {
      const double h = 1e-5;
      const ReferenceSample a = ref->sample(t - h), b = ref->sample(t + h), r = ref->sample(t), base = plain->sample(t);
      // THEN ψ_d = yaw_rad + A sin(ω t) exactly (the position untouched),
      EXPECT_NEAR(r.yaw[0], 0.3 + 0.4 * std::numbers::pi * std::sin(2.5 * t), 1e-14) << to_string(p.type);
      EXPECT_EQ(r.position[0], base.position[0]) << to_string(p.type);
      // AND each derivative is the central difference of the one below: the truncation error is
      // h²/6·|ψ^(d+3)| ≤ 1e-10/6 · A ω^(d+3) ≤ 6e-9 for d ≤ 3 (A ω^6 ≈ 307), rounding 1e-16·|ψ^(d)|/h ≤ 1e-9,
      // so 1e-8 relative to the largest of them fails any wrong sign or factor (each is ≥ A ω ≈ 3 at a peak).
      for (int d = 0; d < 4; ++d) {
        const double fd = (b.yaw[d] - a.yaw[d]) / (2 * h);
        const double tol = 1e-8 * (1.0 + std::abs(r.yaw[d + 1]) + std::abs(r.yaw[d]));
        EXPECT_NEAR(fd, r.yaw[d + 1], tol) << to_string(p.type) << " t=" << t << " d=" << d;
      }
    }
  }
}

TEST(Reference, NoYawSwingLeavesTheYawConstant) {
  // A rate alone (amplitude 0) swings nothing: the paper's constant yaw, exactly.
  ReferenceParams p = every_type()[1];
  p.yaw_rad = std::numbers::pi / 3;
  p.yaw_swing_rate_radps = 2.5;
  const ReferenceSample r = make_reference(p)->sample(3.3);
  EXPECT_EQ(r.yaw[0], std::numbers::pi / 3);
  for (int d = 1; d < 5; ++d) EXPECT_EQ(r.yaw[d], 0.0);
}

TEST(Reference, PaperHelixAndCircleFormulas) {
  ReferenceParams h = every_type()[0];
  h.center_m.setZero();
  h.phase_rad = 0;
  const auto helix = make_reference(h);
  const double t = 7.3;
  const ReferenceSample s = helix->sample(t);
  EXPECT_NEAR(s.position[0].x(), 0.5 * std::cos(t / 2), 1e-15);
  EXPECT_NEAR(s.position[0].y(), 0.5 * std::sin(t / 2), 1e-15);
  EXPECT_NEAR(s.position[0].z(), 1 + t / 10, 1e-15);
  const auto circle = make_reference(every_type()[1]);
  const ReferenceSample c = circle->sample(t);
  const double w = std::numbers::pi / 20;
  EXPECT_NEAR(c.position[0].x(), 0.5 * std::cos(w * t), 1e-15);
  EXPECT_NEAR(c.position[0].z(), 3 - 2 * std::cos(w * t), 1e-15);
  EXPECT_NEAR(c.position[2].z(), 2 * w * w * std::cos(w * t), 1e-15);
}

TEST(Reference, WaypointSplinePassesThroughPointsIsSmoothAndStartsAndEndsAtRest) {
  const ReferenceParams p = every_type()[4];
  const auto ref = make_reference(p);
  for (const Waypoint& w : p.points) EXPECT_LT((ref->sample(w.t_s).position[0] - w.position_m).norm(), 1e-12);
  for (int d = 1; d <= 2; ++d) {
    EXPECT_LT(ref->sample(0.0).position[d].norm(), 1e-12);
    EXPECT_LT(ref->sample(9.0 - 1e-12).position[d].norm(), 1e-9);
  }
  // C⁴ at the interior knots: derivatives 1..4 agree from both sides.
  for (double knot : {3.0, 5.0}) {
    const ReferenceSample l = ref->sample(knot - 1e-9), r = ref->sample(knot + 1e-9);
    for (int d = 1; d <= 4; ++d) EXPECT_LT((l.position[d] - r.position[d]).norm(), 1e-6 * (1 + l.position[d].norm()));
  }
  // Outside the time span the reference holds the end points.
  EXPECT_LT((ref->sample(-1).position[0] - p.points.front().position_m).norm(), 1e-15);
  EXPECT_LT((ref->sample(20).position[0] - p.points.back().position_m).norm(), 1e-15);
}

TEST(Reference, InvalidParametersAreRejected) {
  ReferenceParams w;
  w.type = ReferenceType::waypoints;
  EXPECT_THROW(make_reference(w), std::invalid_argument);  // no points
  w.points = {{1, {0, 0, 1}}, {1, {1, 0, 1}}};
  EXPECT_THROW(make_reference(w), std::invalid_argument);  // times not increasing
  ReferenceParams h;
  h.type = ReferenceType::helix;
  h.radius_m = std::nan("");
  EXPECT_THROW(make_reference(h), std::invalid_argument);
}

TEST(VirtualVehicle, HoverThrustAndDirectionsFollowEq31) {
  VehicleParams p;
  ReferenceParams o;
  o.type = ReferenceType::hover;
  const VirtualReference v = virtual_reference(setpoint_at(*make_reference(o), 0), p);
  EXPECT_DOUBLE_EQ(v.thrust_n, p.mass_kg * p.gravity_mps2);
  EXPECT_EQ(v.u_x, 0.0);
  const ReferenceSample s = make_reference(every_type()[0])->sample(2.0);
  const VirtualReference h = virtual_reference(setpoint_at(*make_reference(every_type()[0]), 2.0), p);
  // Eq. 31: ẍ_d = u_xd U1d / m.
  EXPECT_NEAR(h.u_x * h.thrust_n / p.mass_kg, s.position[2].x(), 1e-15);
  EXPECT_NEAR(h.u_y * h.thrust_n / p.mass_kg, s.position[2].y(), 1e-15);
}

}  // namespace
}  // namespace quadtrack
