#include "control/drag_feedforward.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "math/rotations.hpp"

namespace quadtrack {

DragFeedforward::DragFeedforward(const VehicleParams& nominal, const std::optional<RotorTable>& rotors) : nominal_(nominal) {
  const AeroParams& a = nominal_.aero;
  if (!a.enabled || !a.rotor_terms()) return;
  for (int i = 0; i < 4; ++i) {
    const double kf = rotors ? (*rotors)[i].thrust_coefficient : 0.0;
    if (!(kf > 0.0)) {
      std::ostringstream os;
      os << "drag_feedforward: vehicle.aero's rotor terms need the rotor speeds, and rotor " << i + 1
         << " has no thrust coefficient (plant.actuator.thrust_coefficient_n_s2)";
      throw std::invalid_argument(os.str());
    }
    inverse_sqrt_kf_[i] = 1.0 / std::sqrt(4.0 * kf);
  }
}

Vector3d DragFeedforward::force(const Setpoint& r) const {
  const AeroParams& a = nominal_.aero;
  if (!a.enabled) return Vector3d::Zero();
  // The reference's velocity in the level frame of its yaw.
  const Matrix3d level = rotation_body_to_inertial(Vector3d(0.0, 0.0, r.yaw_rad));
  const Vector3d v = level.transpose() * r.velocity_mps;
  Vector3d d = -v.norm() * a.parasitic_drag.cwiseProduct(v);
  if (a.rotor_terms()) {
    const double thrust = nominal_.mass_kg * (r.acceleration_mps2 + Vector3d(0, 0, nominal_.gravity_mps2)).norm();
    const double speed_sum = std::sqrt(thrust) * inverse_sqrt_kf_.sum();
    d -= speed_sum * Vector3d(a.rotor_drag * v.x(), a.rotor_drag * v.y(), a.induced_inflow * v.z());
    d.z() += 4.0 * a.translational_lift * (v.x() * v.x() + v.y() * v.y());
  }
  return level * d;
}

Setpoint DragFeedforward::compensated(const Setpoint& r) const {
  if (!nominal_.aero.enabled) return r;
  // Ḋ and D̈ along the setpoint's Taylor series: h = 1 ms keeps the truncation (h² × D's fourth
  // derivative) and the rounding (ε D / h² ≈ 1e-10 N/s²) far below the millimetres this is about.
  constexpr double h = 1e-3;
  const Vector3d d0 = force(r), dp = force(r.extrapolated(h)), dm = force(r.extrapolated(-h));
  const double m = nominal_.mass_kg;
  Setpoint out = r;
  out.acceleration_mps2 -= d0 / m;
  out.jerk_mps3 -= (dp - dm) / (2.0 * h * m);
  out.snap_mps4 -= (dp - 2.0 * d0 + dm) / (h * h * m);
  return out;
}

}  // namespace quadtrack
