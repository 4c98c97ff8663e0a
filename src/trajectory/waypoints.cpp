#include "trajectory/waypoints.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack {

namespace {
// d-th derivative of the basis [1 s s² s³ s⁴ s⁵] w.r.t. s.
Eigen::Matrix<double, 1, 6> basis(double s, int d) {
  Eigen::Matrix<double, 1, 6> b = Eigen::Matrix<double, 1, 6>::Zero();
  for (int k = d; k < 6; ++k) {
    double f = 1.0;
    for (int j = 0; j < d; ++j) f *= (k - j);
    b[k] = f * std::pow(s, k - d);
  }
  return b;
}
}  // namespace

MinimumJerkSpline::MinimumJerkSpline(const std::vector<Waypoint>& points, double yaw_rad)
    : first_(points.front().position_m), last_(points.back().position_m), yaw_rad_(yaw_rad) {
  for (const Waypoint& p : points) knots_.push_back(p.t_s);
  const int n = static_cast<int>(points.size()) - 1;  // segments
  if (n < 1) return;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(6 * n, 6 * n);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(6 * n, 3);
  int row = 0;
  for (int i = 0; i < n; ++i) {
    A.block(row, 6 * i, 1, 6) = basis(0.0, 0);
    b.row(row++) = points[i].position_m.transpose();
    A.block(row, 6 * i, 1, 6) = basis(1.0, 0);
    b.row(row++) = points[i + 1].position_m.transpose();
  }
  auto seg_len = [&](int i) { return knots_[i + 1] - knots_[i]; };
  for (int j = 1; j < n; ++j) {  // continuity of derivatives 1..4 at interior knot j
    for (int d = 1; d <= 4; ++d) {
      // Scaled by T^d of the left segment so that rows are O(1).
      const double ratio = std::pow(seg_len(j - 1) / seg_len(j), d);
      A.block(row, 6 * (j - 1), 1, 6) = basis(1.0, d);
      A.block(row, 6 * j, 1, 6) = -ratio * basis(0.0, d);
      ++row;
    }
  }
  for (int d = 1; d <= 2; ++d) {
    A.block(row++, 0, 1, 6) = basis(0.0, d);
    A.block(row++, 6 * (n - 1), 1, 6) = basis(1.0, d);
  }
  const Eigen::MatrixXd c = A.fullPivLu().solve(b);
  for (int i = 0; i < n; ++i) coeffs_.push_back(c.block(6 * i, 0, 6, 3));
}

ReferenceSample MinimumJerkSpline::sample(double t) const {
  ReferenceSample r;
  for (int d = 0; d < 5; ++d) {
    r.position[d].setZero();
    r.yaw[d] = 0.0;
  }
  r.yaw[0] = yaw_rad_;
  if (coeffs_.empty() || t <= knots_.front()) {
    r.position[0] = first_;
    return r;
  }
  if (t >= knots_.back()) {
    r.position[0] = last_;
    return r;
  }
  const auto it = std::upper_bound(knots_.begin(), knots_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - knots_.begin()) - 1;
  const double T = knots_[i + 1] - knots_[i];
  const double s = (t - knots_[i]) / T;
  for (int d = 0; d < 5; ++d) {
    r.position[d] = (basis(s, d) * coeffs_[i]).transpose() / std::pow(T, d);
  }
  return r;
}

}  // namespace quadtrack
