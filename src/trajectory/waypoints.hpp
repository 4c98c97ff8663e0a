#pragma once
// Minimum-jerk and minimum-snap splines through timed waypoints (reference.spline).
//
// Minimising ∫‖x⁽ᵏ⁾‖² through fixed interior points (k = 3: jerk, k = 4: snap) gives one polynomial of
// degree 2k − 1 per segment (the Euler–Lagrange condition x⁽²ᵏ⁾ = 0) with the 1st to (2k − 2)th derivatives
// continuous at interior knots (the natural transversality conditions): quintics, C⁴, for jerk; septics,
// C⁶, for snap. Boundary conditions: the 1st to (k − 1)th derivatives zero at the first and last point
// (jerk: at rest, zero velocity and acceleration, the jerk free; snap: also zero jerk, the snap free).
// The minimum-snap spline is the equality-constrained problem of RotorPy's MinSnap (degree 7, zero
// velocity, acceleration and jerk at both ends; tests/outputs/test_minsnap_oracle.py solves RotorPy's
// formulation with cvxopt and compares). The 2k·n × 2k·n linear system is solved once at construction;
// before the first time the reference holds the first point, after the last time the last point. The yaw
// is the constant yaw_rad plus the same spline through the points' yaw_rad (all 0 when none is given, so
// the yaw is then constant to the bit).
#include <vector>

#include <Eigen/Dense>

#include "trajectory/reference.hpp"

namespace quadtrack {

class WaypointSpline final : public Reference {
 public:
  WaypointSpline(const std::vector<Waypoint>& points, double yaw_rad, SplineOrder order = SplineOrder::minimum_jerk);
  ReferenceSample sample(double t_s) const override;

  static constexpr int kMaxCoefficients = 8;  ///< degree 7 (minimum snap)
  using Coefficients = Eigen::Matrix<double, Eigen::Dynamic, 3, 0, kMaxCoefficients, 3>;    ///< x, y, z
  using YawCoefficients = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxCoefficients, 1>;  ///< ψ

 private:
  int coefficients_;                          ///< 2k: 6 (jerk) or 8 (snap)
  std::vector<double> knots_;                 ///< t_0 < t_1 < ... < t_n
  std::vector<Coefficients> coeffs_;          ///< per segment, in normalised time s ∈ [0, 1]
  std::vector<YawCoefficients> yaw_coeffs_;   ///< per segment; empty when no point gives a yaw
  Eigen::Vector4d first_, last_;  ///< [x y z ψ] held before the first and after the last time
  double yaw_rad_;
};

}  // namespace quadtrack
