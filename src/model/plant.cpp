#include "model/plant.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "math/rotations.hpp"

namespace quadtrack {

PlantParams PlantParams::from_nominal(const VehicleParams& nominal, double mass_scale, const Vector3d& inertia_scale,
                                      const Vector3d& cross, const ActuatorParams& actuator) {
  PlantParams p;
  p.mass_kg = mass_scale * nominal.mass_kg;
  p.gravity_mps2 = nominal.gravity_mps2;
  p.arm_length_m = nominal.arm_length_m;
  p.inertia_kgm2 = inertia_scale.cwiseProduct(nominal.inertia_kgm2).asDiagonal();
  p.inertia_kgm2(0, 1) = p.inertia_kgm2(1, 0) = cross[0];
  p.inertia_kgm2(0, 2) = p.inertia_kgm2(2, 0) = cross[1];
  p.inertia_kgm2(1, 2) = p.inertia_kgm2(2, 1) = cross[2];
  p.actuator = actuator;
  p.aero = nominal.aero;
  return p;
}

void PlantParams::validate() const {
  std::ostringstream os;
  if (!std::isfinite(mass_kg) || mass_kg <= 0) {
    os << "plant mass " << mass_kg << " kg: expected a finite mass > 0";
  } else if (!linear_drag_nspm.allFinite() || linear_drag_nspm.minCoeff() < 0) {
    os << "plant.linear_drag_nspm: expected finite coefficients >= 0";
  } else if (!inertia_kgm2.allFinite() || (inertia_kgm2 - inertia_kgm2.transpose()).norm() > 1e-15) {
    os << "plant inertia tensor must be finite and symmetric";
  } else if (const Vector3d e = Eigen::SelfAdjointEigenSolver<Matrix3d>(inertia_kgm2).eigenvalues();
             e.minCoeff() <= 0 || e.maxCoeff() > max_principal_ratio * (e.sum() - e.maxCoeff()) * (1 + 1e-12)) {
    // A rigid body's tensor is positive definite and its principal moments (the eigenvalues) obey the
    // triangle inequality I_1 <= I_2 + I_3; slack 1e-12 relative, for a lamina written in decimals.
    os << "plant.inertia_scale, plant.cross_inertia_kgm2: the plant's inertia tensor has principal moments "
       << e[0] << ", " << e[1] << ", " << e[2] << " kg m^2: expected "
       << (e.minCoeff() <= 0 ? std::string("all > 0 (a positive definite tensor)")
           : max_principal_ratio <= 1 ? std::string("each at most the sum of the other two (a rigid body's)")
                                      : "each at most " + std::to_string(max_principal_ratio) +
                                            " times the sum of the other two (1 % beyond the source's own inertia, "
                                            "which is not a rigid body's; scale it uniformly)");
  } else if (aero.enabled && aero.rotor_terms() && !actuator.speed_model()) {
    os << "vehicle.aero: the rotor terms (rotor_drag, induced_inflow, translational_lift, flapping_moment) act on "
          "the rotor speeds: expected the speed model (plant.actuator.mode: rotors with thrust_coefficient_n_s2), "
          "or those coefficients 0";
  } else {
    actuator.validate();
    // What the mixer can give with zero torque: each rotor at its share of the collective, within its own
    // limits (four equal rotors around the centre: 4 f_max; off-centre or with a weak rotor: less).
    const double all_rotors_n =
        actuator.mode == ActuatorMode::rotors ? actuator.collective_thrust_range(arm_length_m).second : 0.0;
    if (actuator.mode == ActuatorMode::rotors && all_rotors_n <= mass_kg * gravity_mps2) {
      std::ostringstream t;
      if (actuator.layout == RotorLayout::table)
        t << "plant.actuator.rotors";
      else
        t << "plant.actuator.rotor_thrust_max_n = " << actuator.rotor_thrust_max_n;
      t << ": the rotors give at most " << all_rotors_n << " N with no torque, not more than the plant weight "
        << mass_kg * gravity_mps2 << " N (thrust-to-weight must exceed 1)";
      throw std::invalid_argument(t.str());
    }
    if (actuator.mode == ActuatorMode::wrench && actuator.thrust_max_n <= mass_kg * gravity_mps2) {
      std::ostringstream t;
      t << "plant.actuator.thrust_max_n = " << actuator.thrust_max_n << ": not more than the plant weight "
        << mass_kg * gravity_mps2 << " N (thrust-to-weight must exceed 1)";
      throw std::invalid_argument(t.str());
    }
    return;
  }
  throw std::invalid_argument(os.str());
}

Vector4d QuadrotorPlant::rotor_thrust(const PlantVector& x) const {
  const ActuatorParams& a = params_.actuator;
  return a.speed_model() ? Vector4d(thrust_coefficient_.array() * x.segment<4>(13).array().square()) : Vector4d(x.segment<4>(13));
}

void QuadrotorPlant::set_rotor_thrust(PlantVector& x, const Vector4d& f) const {
  const ActuatorParams& a = params_.actuator;
  x.segment<4>(13) = a.speed_model() ? Vector4d((f.cwiseMax(0.0).array() / thrust_coefficient_.array()).sqrt()) : f;
}

Vector4d QuadrotorPlant::acting_rotor_speed(const PlantVector& x, const ActuatorCommand& u) const {
  if (params_.actuator.motor_time_constant_s > 0) return x.segment<4>(13);
  return (u.rotor_thrust_cmd_n.cwiseMax(0.0).array() / thrust_coefficient_.array()).sqrt();
}

void QuadrotorPlant::aero_wrench(const PlantVector& x, const ActuatorCommand& u, const Vector3d& wind, Vector3d& force,
                                 Vector3d& moment) const {
  aero_wrench(x, attitude(x).toRotationMatrix(), u, wind, force, moment);
}

void QuadrotorPlant::aero_wrench(const PlantVector& x, const Matrix3d& R, const ActuatorCommand& u, const Vector3d& wind,
                                 Vector3d& force, Vector3d& moment) const {
  const AeroParams& a = params_.aero;
  const Vector3d va = R.transpose() * (x.segment<3>(3) - wind);  // airspeed, body frame
  force = -va.norm() * a.parasitic_drag.cwiseProduct(va);
  moment.setZero();
  if (!a.rotor_terms()) return;
  const Vector3d w = body_rate(x);
  const Vector4d speed = acting_rotor_speed(x, u);
  for (int i = 0; i < 4; ++i) {
    const Vector3d& r = actuator_.rotors()[i].position_m;
    const Vector3d vi = va + w.cross(r);  // the hub's airspeed
    Vector3d h = -speed[i] * Vector3d(a.rotor_drag * vi.x(), a.rotor_drag * vi.y(), a.induced_inflow * vi.z());
    h.z() += a.translational_lift * (vi.x() * vi.x() + vi.y() * vi.y());
    force += h;
    moment += r.cross(h) - a.flapping_moment * speed[i] * vi.cross(Vector3d::UnitZ());
  }
}

QuadrotorPlant::QuadrotorPlant(const PlantParams& params)
    : params_(params), actuator_(params.actuator, params.arm_length_m),
      inertia_inverse_(params.inertia_kgm2.inverse()) {
  for (int i = 0; i < 4; ++i) thrust_coefficient_[i] = actuator_.rotors()[i].thrust_coefficient;
}

Vector4d QuadrotorPlant::applied_body_wrench(const PlantVector& x, const ActuatorCommand& u) const {
  if (params_.actuator.mode == ActuatorMode::wrench) {
    Vector4d w;
    w << u.thrust_n, u.torque_body_nm;
    return w;
  }
  return actuator_.wrench_from_rotors(acting_rotor_thrust(x, u));
}

PlantVector QuadrotorPlant::derivative(const PlantVector& x, const ActuatorCommand& u, const Vector6d& d,
                                       const Vector3d& wind) const {
  const Eigen::Quaterniond q(x[6], x[7], x[8], x[9]);
  const Vector3d w = body_rate(x);
  const Vector4d wrench = applied_body_wrench(x, u);
  const Matrix3d& J = params_.inertia_kgm2;
  // R(q) e3 with q as integrated (|q| = 1 to rounding; the simulator renormalises every step).
  const double n2 = q.squaredNorm();
  const Vector3d thrust_dir(2.0 * (q.x() * q.z() + q.w() * q.y()) / n2, 2.0 * (q.y() * q.z() - q.w() * q.x()) / n2,
                            1.0 - 2.0 * (q.x() * q.x() + q.y() * q.y()) / n2);

  PlantVector dx;
  dx.segment<3>(0) = x.segment<3>(3);
  const Vector3d drag = params_.linear_drag_nspm.cwiseProduct(wind - x.segment<3>(3));
  dx.segment<3>(3) = (thrust_dir * wrench[0] + d.head<3>() + drag) / params_.mass_kg -
                     Vector3d(0.0, 0.0, params_.gravity_mps2);
  // q̇ = ½ q ⊗ [0, ω]
  dx[6] = -0.5 * (q.x() * w.x() + q.y() * w.y() + q.z() * w.z());
  dx[7] = 0.5 * (q.w() * w.x() + q.y() * w.z() - q.z() * w.y());
  dx[8] = 0.5 * (q.w() * w.y() + q.z() * w.x() - q.x() * w.z());
  dx[9] = 0.5 * (q.w() * w.z() + q.x() * w.y() - q.y() * w.x());
  dx.segment<3>(10) = inertia_inverse_ * (wrench.tail<3>() + d.tail<3>() - w.cross(J * w));
  if (params_.aero.enabled) {
    Vector3d force, moment;
    const Matrix3d R = attitude(x).toRotationMatrix();  // once per evaluation, for both directions
    aero_wrench(x, R, u, wind, force, moment);
    dx.segment<3>(3) += R * force / params_.mass_kg;
    dx.segment<3>(10) += inertia_inverse_ * moment;
  }
  if (params_.actuator.mode == ActuatorMode::rotors && params_.actuator.motor_time_constant_s > 0) {
    const ActuatorParams& a = params_.actuator;
    const Vector4d target = a.speed_model() ? Vector4d((u.rotor_thrust_cmd_n.cwiseMax(0.0).array() / thrust_coefficient_.array()).sqrt())
                                            : u.rotor_thrust_cmd_n;
    dx.segment<4>(13) = (target - x.segment<4>(13)) / a.motor_time_constant_s;
  } else {
    dx.segment<4>(13).setZero();
  }
  return dx;
}

VehicleState QuadrotorPlant::observe(const PlantVector& x) {
  EulerTrig trig;
  return observe(x, trig);
}

VehicleState QuadrotorPlant::observe(const PlantVector& x, EulerTrig& trig) {
  VehicleState s;
  s.position_m = x.segment<3>(0);
  s.velocity_mps = x.segment<3>(3);
  s.euler_rad = euler_from_rotation(attitude(x).toRotationMatrix());
  trig = EulerTrig(s.euler_rad);
  s.euler_rate_radps = body_rate_to_euler_rate(trig) * body_rate(x);
  return s;
}

PlantVector QuadrotorPlant::from_state(const VehicleState& s, const Vector4d& rotor_thrust_n) {
  PlantVector x;
  x.segment<3>(0) = s.position_m;
  x.segment<3>(3) = s.velocity_mps;
  const Eigen::Quaterniond q = quaternion_from_euler(s.euler_rad);
  x.segment<4>(6) << q.w(), q.x(), q.y(), q.z();
  x.segment<3>(10) = euler_rate_to_body_rate(s.euler_rad) * s.euler_rate_radps;
  x.segment<4>(13) = rotor_thrust_n;
  return x;
}

}  // namespace quadtrack
