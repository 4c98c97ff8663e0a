#include "metrics/metrics.hpp"

#include <algorithm>
#include <cmath>

#include "math/rotations.hpp"

namespace quadtrack {

std::array<double, 6> tracking_errors(const Sample& s) {
  std::array<double, 6> e{};
  for (int i = 0; i < 3; ++i) e[i] = s.state.position_m[i] - s.position_ref[i];
  e[3] = s.state.euler_rad.x() - s.euler_ref.x();
  e[4] = s.state.euler_rad.y() - s.euler_ref.y();
  e[5] = wrap_angle(s.state.euler_rad.z() - s.euler_ref.z());
  return e;
}

TrackingMetrics compute_metrics(const std::vector<Sample>& record, double t0, double t1) {
  TrackingMetrics m;
  bool first = true;
  std::array<double, 6> prev{};
  double t_prev = 0.0;
  for (const Sample& s : record) {
    if (s.t < t0 - 1e-12 || s.t > t1 + 1e-12) continue;
    const std::array<double, 6> e = tracking_errors(s);
    if (first) {
      m.t_start_s = s.t;
      first = false;
    } else {
      const double h = s.t - t_prev;
      for (int i = 0; i < 6; ++i) {
        m.ise[i] += 0.5 * h * (prev[i] * prev[i] + e[i] * e[i]);
        m.iae[i] += 0.5 * h * (std::abs(prev[i]) + std::abs(e[i]));
      }
    }
    for (int i = 0; i < 6; ++i) m.max_abs_error[i] = std::max(m.max_abs_error[i], std::abs(e[i]));
    prev = e;
    t_prev = s.t;
    m.t_end_s = s.t;
  }
  const double T = m.t_end_s - m.t_start_s;
  for (int i = 0; i < 6; ++i) m.rmse[i] = T > 0 ? std::sqrt(m.ise[i] / T) : 0.0;
  return m;
}

}  // namespace quadtrack
