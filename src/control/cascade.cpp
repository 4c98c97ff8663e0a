#include "control/cascade.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace quadtrack {

int whole_ratio(double outer, double inner, const char* what) {
  const double r = outer / inner;
  const double n = std::round(r);
  if (!(n >= 1.0) || std::abs(r - n) > 1e-9 * n) {
    std::ostringstream os;
    os << what << ": " << outer << " s is not a whole multiple of " << inner << " s";
    throw std::invalid_argument(os.str());
  }
  return static_cast<int>(n);
}

UnderactuatedHinfCascade::UnderactuatedHinfCascade(const VehicleParams& nominal, const InnerParams& inner,
                                                   const OuterParams& outer, const Reference& reference)
    : nominal_(nominal), reference_(reference), inner_period_s_(1.0 / inner.rate_hz),
      outer_every_(whole_ratio(outer.dt_s, 1.0 / inner.rate_hz, "controller.outer.dt_s")),
      inner_(nominal, inner), outer_(nominal, outer),
      prefilter_(outer.prefilter_bandwidth_radps, 1.0 / inner.rate_hz) {}

void UnderactuatedHinfCascade::reset(const VehicleState& s, double) {
  step_ = 0;
  inner_.reset();
  outer_.reset();
  attitude_target_ = s.euler_rad.head<2>();
  prefilter_.reset(attitude_target_);
  tilt_clamped_ = false;
  hold_.reset(nominal_.mass_kg * nominal_.gravity_mps2);
}

ControlOutput UnderactuatedHinfCascade::update(const VehicleState& s, double t) {
  if (!is_finite(s) || !std::isfinite(t)) return hold_.rejected();
  if (step_ % outer_every_ == 0) {
    const OuterOutput o = outer_.update(s, t, reference_);
    attitude_target_ << o.attitude.roll_rad, o.attitude.pitch_rad;
    tilt_clamped_ = o.attitude.clamped;
  }
  ++step_;

  const ReferenceSample r = reference_.sample(t);
  ActiveReference ar;
  ar.q << r.position[0].z(), prefilter_.value(), r.yaw[0];
  ar.q_dot << r.position[1].z(), prefilter_.rate(), r.yaw[1];
  ar.q_ddot << r.position[2].z(), prefilter_.acceleration(attitude_target_), r.yaw[2];
  const InnerOutput in = inner_.update(s, ar, inner_period_s_);
  prefilter_.step(attitude_target_);

  ControlOutput out;
  out.command = in.gamma_a;
  out.position_ref = r.position[0];
  out.euler_ref << ar.q[1], ar.q[2], ar.q[3];
  out.tilt_clamped = tilt_clamped_;
  return hold_.pass(out);  // a non-finite result (e.g. overflow on absurd input) is held and flagged
}

}  // namespace quadtrack
