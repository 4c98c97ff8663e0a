#pragma once
// Reference prefilter for the attitude setpoints (IMPLEMENTATION_NOTES §4, reconstruction): a
// critically damped second-order filter per channel,  ÿ = ω² (u − y) − 2 ω ẏ,  with the input u held
// between updates and discretised exactly:
//   [y − u; ẏ](t + h) = e^{−ωh} [[1 + ωh, h], [−ω² h, 1 − ωh]] · [y − u; ẏ](t).
// It turns the staircase φ_d, θ_d of the MPC (held for Δt) into a smooth reference with the first two
// derivatives the inner loop needs. 2/ω is its time to reach about 60 % of a step.
#include <Eigen/Dense>

namespace quadtrack {

class SecondOrderPrefilter {
 public:
  SecondOrderPrefilter(double bandwidth_radps, double step_s);

  void reset(const Eigen::Vector2d& value) { y_ = value; y_dot_.setZero(); }
  /// Advances one step with input u; returns nothing, read value(), rate(), acceleration().
  void step(const Eigen::Vector2d& u);

  const Eigen::Vector2d& value() const { return y_; }
  const Eigen::Vector2d& rate() const { return y_dot_; }
  Eigen::Vector2d acceleration(const Eigen::Vector2d& u) const {
    return w_ * w_ * (u - y_) - 2.0 * w_ * y_dot_;
  }

 private:
  double w_;
  Eigen::Matrix2d phi_;
  Eigen::Vector2d y_ = Eigen::Vector2d::Zero();
  Eigen::Vector2d y_dot_ = Eigen::Vector2d::Zero();
};

}  // namespace quadtrack
