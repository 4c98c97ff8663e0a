#pragma once
// The interface every closed-loop controller implements, so the simulator, the CLI and the contract
// tests treat them alike. A controller is called at its own rate by the simulator; it owns its runtime
// state and never throws from `update`: a non-finite measurement, or a result that is not finite, is
// rejected (flagged) and the last good command is held — the output is always finite.
#include <string>

#include "model/vehicle.hpp"

namespace quadtrack {

struct ControlOutput {
  GeneralizedForce command = GeneralizedForce::Zero();  ///< Γ_a = [U1 τ_φ τ_θ τ_ψ] requested
  Vector3d position_ref = Vector3d::Zero();             ///< ξ_d at this time
  Vector3d euler_ref = Vector3d::Zero();                ///< [φ_d θ_d ψ_d] given to the attitude loop
  bool tilt_clamped = false;                            ///< the outer loop hit its tilt limit
  bool input_rejected = false;  ///< non-finite measurement (or a non-finite result): the last command held
};

/// True when every entry of the measured state is finite (the controllers' input check).
inline bool is_finite(const VehicleState& s) {
  return s.position_m.allFinite() && s.velocity_mps.allFinite() && s.euler_rad.allFinite() &&
         s.euler_rate_radps.allFinite();
}

/// The last good command of a controller, so that it never emits a non-finite one.
class CommandHold {
 public:
  void reset(double hover_thrust_n) {
    last_ = ControlOutput{};
    last_.command[0] = hover_thrust_n;
  }
  /// The held command, flagged (for a rejected input).
  ControlOutput rejected() const {
    ControlOutput held = last_;
    held.input_rejected = true;
    return held;
  }
  /// A finite output passes (and is remembered); a non-finite one is replaced by the held one, flagged.
  ControlOutput pass(const ControlOutput& out) {
    if (!out.command.allFinite()) return rejected();
    last_ = out;
    return out;
  }

 private:
  ControlOutput last_;
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// Clears integrators and filters; `s` is the state at `t_s` (initialises setpoint filters).
  virtual void reset(const VehicleState& s, double t_s) = 0;
  /// One step at the controller's rate.
  virtual ControlOutput update(const VehicleState& s, double t_s) = 0;
  /// Period at which `update` must be called [s].
  virtual double period_s() const = 0;
  virtual std::string name() const = 0;
};

}  // namespace quadtrack
