#include "trajectory/waypoints.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include <Eigen/Sparse>
#include <Eigen/SparseLU>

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
  knots_.reserve(points.size());
  for (const Waypoint& p : points) knots_.push_back(p.t_s);
  const int n = static_cast<int>(points.size()) - 1;  // segments
  if (n < 1) return;
  // The 6n×6n system in an order that keeps it banded (each row touches at most two neighbouring
  // segments' 12 coefficients): the start's rest conditions, then per segment its two end positions
  // and the continuity of derivatives 1..4 at its right knot, then the end's rest conditions. A sparse
  // LU in that natural order fills in only within the band, so the solve is O(n) in time and memory.
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> entries;
  entries.reserve(static_cast<std::size_t>(n) * 6 * 12);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(6 * n, 3);
  int row = 0;
  auto put = [&](int r, int segment, const Eigen::Matrix<double, 1, 6>& coeffs, double scale) {
    for (int k = 0; k < 6; ++k)
      if (coeffs[k] != 0.0) entries.emplace_back(r, 6 * segment + k, scale * coeffs[k]);
  };
  for (int d = 1; d <= 2; ++d) put(row++, 0, basis(0.0, d), 1.0);
  auto seg_len = [&](int i) { return knots_[i + 1] - knots_[i]; };
  for (int i = 0; i < n; ++i) {
    put(row, i, basis(0.0, 0), 1.0);
    b.row(row++) = points[i].position_m.transpose();
    put(row, i, basis(1.0, 0), 1.0);
    b.row(row++) = points[i + 1].position_m.transpose();
    if (i + 1 < n) {
      for (int d = 1; d <= 4; ++d) {  // continuity at knot i+1, scaled by T_i^d so that rows are O(1)
        const double ratio = std::pow(seg_len(i) / seg_len(i + 1), d);
        put(row, i, basis(1.0, d), 1.0);
        put(row, i + 1, basis(0.0, d), -ratio);
        ++row;
      }
    }
  }
  for (int d = 1; d <= 2; ++d) put(row++, n - 1, basis(1.0, d), 1.0);
  Eigen::SparseMatrix<double> A(6 * n, 6 * n);
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::NaturalOrdering<int>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success)
    throw std::invalid_argument("reference.points: the spline's system is singular (times too close together?)");
  const Eigen::MatrixXd c = lu.solve(b);
  coeffs_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    coeffs_.push_back(c.block(6 * i, 0, 6, 3));
    // The position and its first four derivatives on the segment are coefficients over T^d: finite, or
    // the waypoints are refused here, naming the segment, rather than sampled as NaN later.
    const double T = seg_len(i);
    if (!coeffs_.back().allFinite() || !std::isfinite(coeffs_.back().cwiseAbs().maxCoeff() / std::pow(T, 4))) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "reference.points[%d].t_s = %.9g: expected a time far enough after the previous point's %.9g s "
                    "that the spline's derivatives stay finite",
                    i + 1, knots_[i + 1], knots_[i]);
      throw std::invalid_argument(msg);
    }
  }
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
