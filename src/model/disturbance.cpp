#include "model/disturbance.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadtrack {

void Disturbance::validate() const {
  std::ostringstream os;
  if (!std::isfinite(t_s) || t_s < 0) {
    os << "t_s = " << t_s << ": expected a finite time >= 0";
  } else if (type != DisturbanceType::step && type != DisturbanceType::dryden &&
             (!std::isfinite(duration_s) || duration_s <= 0)) {
    os << "duration_s = " << duration_s << ": expected a finite duration > 0";
  } else if (!force_n.allFinite() || !moment_nm.allFinite()) {
    os << "force_n/moment_nm: expected finite values";
  } else {
    return;
  }
  throw std::invalid_argument(os.str());
}

Vector6d disturbance_at(const std::vector<Disturbance>& schedule, double t) {
  Vector6d total = Vector6d::Zero();
  for (const Disturbance& d : schedule) {
    if (t < d.t_s || d.type == DisturbanceType::dryden) continue;
    double scale = 1.0;
    if (d.type == DisturbanceType::ramp) {
      scale = std::min(1.0, (t - d.t_s) / d.duration_s);
    } else if (d.type == DisturbanceType::pulse && t >= d.t_s + d.duration_s) {
      continue;
    } else if (d.type == DisturbanceType::one_minus_cosine) {
      if (t > d.t_s + d.duration_s) continue;
      scale = 0.5 * (1.0 - std::cos(2.0 * 3.141592653589793 * (t - d.t_s) / d.duration_s));
    }
    total.head<3>() += scale * d.force_n;
    total.tail<3>() += scale * d.moment_nm;
  }
  return total;
}

}  // namespace quadtrack
