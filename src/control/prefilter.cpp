#include "control/prefilter.hpp"

#include <cmath>

namespace quadtrack {

SecondOrderPrefilter::SecondOrderPrefilter(double w, double h) : w_(w) {
  const double e = std::exp(-w * h);
  phi_ << e * (1.0 + w * h), e * h,  //
      -e * w * w * h, e * (1.0 - w * h);
}

void SecondOrderPrefilter::step(const Eigen::Vector2d& u) {
  for (int c = 0; c < 2; ++c) {
    const Eigen::Vector2d dev(y_[c] - u[c], y_dot_[c]);
    const Eigen::Vector2d next = phi_ * dev;
    y_[c] = u[c] + next[0];
    y_dot_[c] = next[1];
  }
}

}  // namespace quadtrack
