#pragma once
// Minimum-jerk spline through timed waypoints.
//
// Jerk-optimal interpolation of fixed interior points gives one quintic per segment with the 1st to
// 4th derivatives continuous at interior knots (the Euler–Lagrange condition x⁽⁶⁾ = 0 plus the natural
// transversality conditions). Boundary conditions: zero velocity and acceleration at the first and last
// point. The 6n×6n linear system is solved once at construction; before the first time the reference
// holds the first point, after the last time the last point.
#include <vector>

#include <Eigen/Dense>

#include "trajectory/reference.hpp"

namespace quadtrack {

class MinimumJerkSpline final : public Reference {
 public:
  MinimumJerkSpline(const std::vector<Waypoint>& points, double yaw_rad);
  ReferenceSample sample(double t_s) const override;

 private:
  std::vector<double> knots_;                 ///< t_0 < t_1 < ... < t_n
  std::vector<Eigen::Matrix<double, 6, 3>> coeffs_;  ///< per segment, in normalised time s ∈ [0, 1]
  Eigen::Vector3d first_, last_;
  double yaw_rad_;
};

}  // namespace quadtrack
