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
using Basis = Eigen::Matrix<double, 1, Eigen::Dynamic, Eigen::RowMajor, 1, WaypointSpline::kMaxCoefficients>;
// d-th derivative of the basis [1 s s² … s^(n−1)] w.r.t. s, into a zeroed row of n entries.
template <typename Row>
Row filled(Row b, double s, int d) {
  for (int k = d; k < b.size(); ++k) {
    double f = 1.0;
    for (int j = 0; j < d; ++j) f *= (k - j);
    b[k] = f * std::pow(s, k - d);
  }
  return b;
}
Basis basis(int n, double s, int d) { return filled(Basis(Basis::Zero(n)), s, d); }

// The same basis at a fixed size N, for sampling: a fixed-size product sums in the order the minimum-jerk
// spline always has (so its samples stay the same to the bit).
template <int N>
Eigen::Matrix<double, 1, N> fixed_basis(double s, int d) {
  return filled(Eigen::Matrix<double, 1, N>(Eigen::Matrix<double, 1, N>::Zero()), s, d);
}

template <int N>
void sample_segment(const WaypointSpline::Coefficients& c, const WaypointSpline::YawCoefficients* yaw, double s, double T,
                    ReferenceSample& r) {
  const Eigen::Matrix<double, N, 3> cf = c.topRows<N>();
  for (int d = 0; d < 5; ++d) {
    const Eigen::Matrix<double, 1, N> b = fixed_basis<N>(s, d);
    const double Td = std::pow(T, d);
    r.position[d] = (b * cf).transpose() / Td;
    if (yaw) r.yaw[d] += b.dot(yaw->topRows<N>().transpose()) / Td;
  }
}
}  // namespace

WaypointSpline::WaypointSpline(const std::vector<Waypoint>& points, double yaw_rad, SplineOrder order)
    : coefficients_(order == SplineOrder::minimum_snap ? 8 : 6),
      yaw_rad_(yaw_rad) {
  first_ << points.front().position_m, points.front().yaw_rad;
  last_ << points.back().position_m, points.back().yaw_rad;
  const int m = coefficients_;           // 2k coefficients per segment
  const int rest = m / 2 - 1;            // derivatives 1..k−1 zero at both ends
  const int continuous = m - 2;          // derivatives 1..2k−2 continuous at interior knots
  knots_.reserve(points.size());
  for (const Waypoint& p : points) knots_.push_back(p.t_s);
  const int n = static_cast<int>(points.size()) - 1;  // segments
  if (n < 1) return;
  // The m·n × m·n system in an order that keeps it banded (each row touches at most two neighbouring
  // segments' 2m coefficients): the start's rest conditions, then per segment its two end positions
  // and the continuity of derivatives 1..m−2 at its right knot, then the end's rest conditions. A sparse
  // LU in that natural order fills in only within the band, so the solve is O(n) in time and memory.
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> entries;
  entries.reserve(static_cast<std::size_t>(n) * m * 2 * m);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(m * n, 3);
  Eigen::VectorXd b_yaw = Eigen::VectorXd::Zero(m * n);  // solved apart, so that x, y, z are as without a yaw
  int row = 0;
  auto put = [&](int r, int segment, const Basis& coeffs, double scale) {
    for (int k = 0; k < m; ++k)
      if (coeffs[k] != 0.0) entries.emplace_back(r, m * segment + k, scale * coeffs[k]);
  };
  for (int d = 1; d <= rest; ++d) put(row++, 0, basis(m, 0.0, d), 1.0);
  auto seg_len = [&](int i) { return knots_[i + 1] - knots_[i]; };
  for (int i = 0; i < n; ++i) {
    put(row, i, basis(m, 0.0, 0), 1.0);
    b_yaw[row] = points[i].yaw_rad;
    b.row(row++) = points[i].position_m.transpose();
    put(row, i, basis(m, 1.0, 0), 1.0);
    b_yaw[row] = points[i + 1].yaw_rad;
    b.row(row++) = points[i + 1].position_m.transpose();
    if (i + 1 < n) {
      for (int d = 1; d <= continuous; ++d) {  // continuity at knot i+1, scaled by T_i^d so that rows are O(1)
        const double ratio = std::pow(seg_len(i) / seg_len(i + 1), d);
        put(row, i, basis(m, 1.0, d), 1.0);
        put(row, i + 1, basis(m, 0.0, d), -ratio);
        ++row;
      }
    }
  }
  for (int d = 1; d <= rest; ++d) put(row++, n - 1, basis(m, 1.0, d), 1.0);
  Eigen::SparseMatrix<double> A(m * n, m * n);
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseLU<Eigen::SparseMatrix<double>, Eigen::NaturalOrdering<int>> lu;
  lu.compute(A);
  if (lu.info() != Eigen::Success)
    throw std::invalid_argument("reference.points: the spline's system is singular (times too close together?)");
  const Eigen::MatrixXd c = lu.solve(b);
  const bool yaw = !b_yaw.isZero(0.0);
  const Eigen::VectorXd c_yaw = yaw ? Eigen::VectorXd(lu.solve(b_yaw)) : Eigen::VectorXd();
  coeffs_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    coeffs_.push_back(c.block(m * i, 0, m, 3));
    if (yaw) yaw_coeffs_.push_back(c_yaw.segment(m * i, m));
    // The position, the yaw and their first four derivatives on the segment are coefficients over T^d:
    // finite, or the waypoints are refused here, naming the segment, rather than sampled as NaN later.
    const double T = seg_len(i);
    const double largest = std::max(coeffs_.back().cwiseAbs().maxCoeff(), yaw ? yaw_coeffs_.back().cwiseAbs().maxCoeff() : 0.0);
    if (!coeffs_.back().allFinite() || (yaw && !yaw_coeffs_.back().allFinite()) || !std::isfinite(largest / std::pow(T, 4))) {
      char msg[256];
      std::snprintf(msg, sizeof msg,
                    "reference.points[%d].t_s = %.9g: expected a time far enough after the previous point's %.9g s "
                    "that the spline's derivatives stay finite",
                    i + 1, knots_[i + 1], knots_[i]);
      throw std::invalid_argument(msg);
    }
  }
}

ReferenceSample WaypointSpline::sample(double t) const {
  ReferenceSample r;
  for (int d = 0; d < 5; ++d) {
    r.position[d].setZero();
    r.yaw[d] = 0.0;
  }
  r.yaw[0] = yaw_rad_;
  if (coeffs_.empty() || t <= knots_.front()) {
    r.position[0] = first_.head<3>();
    r.yaw[0] += first_[3];
    return r;
  }
  if (t >= knots_.back()) {
    r.position[0] = last_.head<3>();
    r.yaw[0] += last_[3];
    return r;
  }
  const auto it = std::upper_bound(knots_.begin(), knots_.end(), t);
  const std::size_t i = static_cast<std::size_t>(it - knots_.begin()) - 1;
  const double T = knots_[i + 1] - knots_[i];
  const double s = (t - knots_[i]) / T;
  const YawCoefficients* yaw = yaw_coeffs_.empty() ? nullptr : &yaw_coeffs_[i];
  if (coefficients_ == 8) sample_segment<8>(coeffs_[i], yaw, s, T, r);
  else sample_segment<6>(coeffs_[i], yaw, s, T, r);
  return r;
}

}  // namespace quadtrack
