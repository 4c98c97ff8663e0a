#include "math/rotations.hpp"

#include <qt_core/inner.hpp>

#include <algorithm>
#include <cmath>

namespace quadtrack {

EulerTrig::EulerTrig(const Vector3d& e)
    : cf(std::cos(e.x())), sf(std::sin(e.x())), ct(std::cos(e.y())), st(std::sin(e.y())), cp(std::cos(e.z())),
      sp(std::sin(e.z())) {}

Matrix3d rotation_body_to_inertial(const Vector3d& e) { return rotation_body_to_inertial(EulerTrig(e)); }
Matrix3d euler_rate_to_body_rate(const Vector3d& e) { return euler_rate_to_body_rate(EulerTrig(e)); }
Matrix3d body_rate_to_euler_rate(const Vector3d& e) { return body_rate_to_euler_rate(EulerTrig(e)); }

Vector3d thrust_direction(const EulerTrig& t) {
  return Vector3d(t.cp * t.st * t.cf + t.sp * t.sf, t.sp * t.st * t.cf - t.cp * t.sf, t.ct * t.cf);
}

Matrix3d rotation_body_to_inertial(const EulerTrig& t) {
  const double cf = t.cf, sf = t.sf, ct = t.ct, st = t.st, cp = t.cp, sp = t.sp;
  Matrix3d r;
  r << cp * ct, cp * st * sf - sp * cf, cp * st * cf + sp * sf,  //
      sp * ct, sp * st * sf + cp * cf, sp * st * cf - cp * sf,   //
      -st, ct * sf, ct * cf;
  return r;
}

Eigen::Quaterniond quaternion_from_euler(const Vector3d& e) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(e.z(), Vector3d::UnitZ()) * Eigen::AngleAxisd(e.y(), Vector3d::UnitY()) *
                            Eigen::AngleAxisd(e.x(), Vector3d::UnitX()));
}

Vector3d euler_from_rotation(const Matrix3d& R) {
  const Eigen::Vector2d rp = roll_pitch_of(R);
  return {rp.x(), rp.y(), std::atan2(R(1, 0), R(0, 0))};
}

Eigen::Vector2d roll_pitch_of(const Matrix3d& R) {
  return {std::atan2(R(2, 1), R(2, 2)), -std::asin(std::clamp(R(2, 0), -1.0, 1.0))};
}

// W and W⁻¹ of eq. 3: one source with the firmware core (qt_core), in double here.
Matrix3d euler_rate_to_body_rate(const EulerTrig& t) {
  return qt_core::euler_rate_to_body_rate<double>(qt_core::Trig<double>(t.cf, t.sf, t.ct, t.st));
}

Matrix3d body_rate_to_euler_rate(const EulerTrig& t) {
  return qt_core::body_rate_to_euler_rate<double>(qt_core::Trig<double>(t.cf, t.sf, t.ct, t.st));
}

Matrix3d euler_rate_to_body_rate_dot(const Vector3d& e, const Vector3d& ed) {
  const double cf = std::cos(e.x()), sf = std::sin(e.x());
  const double ct = std::cos(e.y()), st = std::sin(e.y());
  const double fd = ed.x(), td = ed.y();
  Matrix3d wd;
  wd << 0.0, 0.0, -ct * td,                              //
      0.0, -sf * fd, cf * ct * fd - sf * st * td,        //
      0.0, -cf * fd, -sf * ct * fd - cf * st * td;
  return wd;
}

Matrix3d skew(const Vector3d& v) {
  Matrix3d s;
  s << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return s;
}

double wrap_angle(double a) { return qt_core::wrap_angle(a); }  // the firmware core's, in double

}  // namespace quadtrack
