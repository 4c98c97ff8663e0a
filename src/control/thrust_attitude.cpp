#include "control/thrust_attitude.hpp"

#include <algorithm>
#include <cmath>

namespace quadtrack {

Matrix3d attitude_from_thrust(const Vector3d& force, double yaw) {
  const Vector3d b3 = force.normalized();
  const Vector3d b1c(std::cos(yaw), std::sin(yaw), 0.0);
  const Vector3d b2 = b3.cross(b1c).normalized();
  const Vector3d b1 = b2.cross(b3);
  Matrix3d r;
  r << b1, b2, b3;
  return r;
}

bool limit_tilt(Vector3d& f, double max_tilt, double min_vertical) {
  bool limited = false;
  if (f.z() < min_vertical) {
    f.z() = min_vertical;
    limited = true;
  }
  const double horizontal = std::hypot(f.x(), f.y());
  const double allowed = f.z() * std::tan(max_tilt);
  if (horizontal > allowed) {
    f.x() *= allowed / horizontal;
    f.y() *= allowed / horizontal;
    limited = true;
  }
  return limited;
}

}  // namespace quadtrack
