#pragma once
// The drag feedforward (controller.outer.drag_feedforward, controller.geometric_se3.drag_feedforward): the
// force the nominal model's aerodynamics (vehicle.aero, model/vehicle.hpp) put on a vehicle that flies the
// reference, added to the acceleration its thrust has to give. Evaluated along the reference, not the
// measured state, as Faessler, Franchi and Scaramuzza's rotor-drag feedforward is ("Differential flatness
// of quadrotor dynamics subject to rotor drag", RA-L 2018), in the level frame of the reference's yaw:
//   v_a = R_ψᵀ ξ̇_d (no wind: the controller does not know it),  Σω = Σ_i √(T_d / (4 k_F,i)),  T_d = m‖ξ̈_d + g e_z‖
//   D = R_ψ [ −|v_a| c_D ⊙ v_a − Σω (k_d v_a,x, k_d v_a,y, k_z v_a,z) + 4 k_h (v_a,x² + v_a,y²) e_z ]
// and the setpoint the controller flies has ξ̈_d − D/m, with its jerk and snap less Ḋ/m and D̈/m (central
// differences along the setpoint's own Taylor series). Left out: the tilt of the body frame (the rotor
// terms act in it; at 0.1 rad their horizontal part changes by 0.5 %), the hubs' airspeed from the body
// rates (it cancels over four equal rotors at equal speed), the flapping moment, and the wind. Its position
// and velocity are the reference's: only what the thrust must do changes.
#include <optional>

#include "control/setpoint.hpp"
#include "model/actuator.hpp"

namespace quadtrack {

class DragFeedforward {
 public:
  /// The nominal aerodynamics with the rotors' thrust coefficients (the rotor terms need them; `rotors`
  /// of a wrench actuator is empty, and then only the parasitic drag is fed forward). Throws
  /// std::invalid_argument when the rotor terms are on and a rotor has no thrust coefficient.
  DragFeedforward(const VehicleParams& nominal, const std::optional<RotorTable>& rotors);
  /// D [N], inertial frame, on a vehicle flying r (zero when vehicle.aero.enabled is false).
  Vector3d force(const Setpoint& r) const;
  /// r with ξ̈_d − D/m, ξ⃛_d − Ḋ/m and ξ⁗_d − D̈/m.
  Setpoint compensated(const Setpoint& r) const;

 private:
  VehicleParams nominal_;
  Vector4d inverse_sqrt_kf_ = Vector4d::Zero();  ///< 1/√(4 k_F,i), so that ω_i = √T_d · this
};

}  // namespace quadtrack
