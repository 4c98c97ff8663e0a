#pragma once
// The interface every closed-loop controller implements, so the simulator, the CLI and the contract
// tests treat them alike:
//
//   estimate (what the sensors give) + Setpoint (+ preview) ──update──▶ BodyCommand {thrust, τ_B}
//
// A controller is called at its own rate; it owns its runtime state, schedules its slower loops by time
// (never by counting calls, so a rejected sample does not shift them), converts its law's coordinates to
// body torques with its *own* attitude estimate (only the plant side may use the true state), and never
// throws from `update`: a non-finite measurement or setpoint, or a result that is not finite, is rejected
// (flagged) and the last good command is held — the output is always finite.
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "control/loop_timer.hpp"
#include "control/setpoint.hpp"
#include "math/rotations.hpp"
#include "model/actuator.hpp"
#include "model/vehicle.hpp"

namespace quadtrack {

struct ControlOutput {
  BodyCommand command;  ///< the request to the allocator
  /// The same request as [U1 τ_η], the generalised torques τ_η = W(η̂)ᵀ τ_B of the paper's model with the
  /// controller's own attitude estimate η̂ (the U1_cmd, tau_*_cmd log columns).
  GeneralizedForce generalized = GeneralizedForce::Zero();
  Vector3d position_ref = Vector3d::Zero();  ///< ξ_d at this time
  Vector3d euler_ref = Vector3d::Zero();     ///< [φ_d θ_d ψ_d] given to the attitude loop
  /// The outer loop's own [φ_d θ_d ψ_d] before a reference prefilter (the paper's controllers: the MPC's
  /// staircase); only meaningful when `has_unfiltered_ref`, else the simulator takes euler_ref.
  Vector3d euler_ref_unfiltered = Vector3d::Zero();
  bool has_unfiltered_ref = false;
  bool tilt_clamped = false;                 ///< the outer loop hit its tilt limit
  bool input_rejected = false;  ///< non-finite measurement (or a non-finite result): the last command held
  bool outer_updated = false;   ///< the slower outer loop (MPC, position loop) ran at this update
  /// Non-null when the controller's own law cannot go on from this estimate (e.g. the paper's Euler-angle
  /// law at |φ| or |θ| = π/2): the run ends `diverged` with this reason. The plant itself has no such
  /// limit (it integrates a quaternion).
  const char* law_failure = nullptr;
};

/// The limit of a law written in ZYX Euler angles (U1 = m(z̈ + g)/(cφ cθ), W(η)⁻¹): the reason to report
/// in ControlOutput::law_failure, or null while |φ|, |θ| < π/2.
inline const char* euler_law_failure(const Vector3d& euler_estimate_rad) {
  if (std::abs(euler_estimate_rad.x()) >= std::numbers::pi / 2) return "|phi| reached pi/2";
  if (std::abs(euler_estimate_rad.y()) >= std::numbers::pi / 2) return "|theta| reached pi/2";
  return nullptr;
}

/// The body command of generalised forces [U1 τ_η] at the estimated attitude: τ_B = W(η̂)⁻ᵀ τ_η.
BodyCommand body_command_from_generalized(const GeneralizedForce& gamma, const Vector3d& euler_estimate_rad);
/// The same from the sines and cosines of η̂ already computed (the paper's inner loop hands them over).
BodyCommand body_command_from_generalized(const GeneralizedForce& gamma, const EulerTrig& euler_estimate_trig);

/// What the allocator did with the last command (reported to the controller after every allocation):
/// which channels it had to give up, and what it applied. Anti-windup reads it.
struct AllocationFeedback {
  bool thrust_limited = false;
  bool roll_pitch_limited = false;
  bool yaw_limited = false;
  BodyCommand achieved;
};

/// A request in the paper's coordinates [U1 τ_η] limited to what the rotors can give *before* it is mixed
/// (docs/CONTROLLERS.md, "Saturation"): U1 is clamped to [4 f_min, 4 f_max] and the yaw acceleration
/// demand ψ̈_c is cut so that the body yaw torque fits the rotors' yaw authority at that thrust. Cutting ψ̈_c
/// (not τ_B,z) also removes the part of the yaw demand that W(η)⁻ᵀ would route into body roll and pitch
/// when the vehicle is tilted, so the roll and pitch channels keep exactly what their laws asked for.
struct LimitedRequest {
  BodyCommand command;            ///< τ_B = W(η̂)⁻ᵀ τ_η of the limited request
  GeneralizedForce generalized;   ///< the limited [U1 τ_η]
  bool thrust_limited = false;
  bool yaw_limited = false;
};
/// `inertia` is the controller's nominal J (body frame); the yaw demand enters τ_B as J·W(η̂)·e3 per
/// unit ψ̈ and τ_η as W(η̂)ᵀ·J·W(η̂)·e3.
LimitedRequest limit_to_rotor_authority(const GeneralizedForce& gamma, const Vector3d& euler_estimate_rad,
                                        const Matrix3d& inertia, const RotorAuthority& authority);
LimitedRequest limit_to_rotor_authority(const GeneralizedForce& gamma, const EulerTrig& euler_estimate_trig,
                                        const Matrix3d& inertia, const RotorAuthority& authority);

/// Conditional integration (anti-windup): ∫e advanced by dt·e, except that while its channel is
/// saturated the integral may only shrink in magnitude; a step that would grow it is skipped.
inline double integrate_conditionally(double integral, double e, double dt_s, bool saturated) {
  const double next = integral + dt_s * e;
  return (!saturated || std::abs(next) <= std::abs(integral)) ? next : integral;
}

/// True when every entry of the measured state is finite (the controllers' input check).
inline bool is_finite(const VehicleState& s) {
  return s.position_m.allFinite() && s.velocity_mps.allFinite() && s.euler_rad.allFinite() &&
         s.euler_rate_radps.allFinite();
}

/// True when every entry of a setpoint is finite.
inline bool is_finite(const Setpoint& p) {
  return p.position_m.allFinite() && p.velocity_mps.allFinite() && p.acceleration_mps2.allFinite() &&
         p.jerk_mps3.allFinite() && p.snap_mps4.allFinite() && std::isfinite(p.yaw_rad) &&
         std::isfinite(p.yaw_rate_radps) && std::isfinite(p.yaw_acceleration_radps2);
}

/// The index of the period of length `period_s` that contains t (t = k·period lands in period k even
/// when k·period is not exactly representable): the clock of every time-scheduled loop.
inline long period_index(double t_s, double period_s) { return static_cast<long>(std::floor(t_s / period_s + 1e-9)); }

/// A slower loop scheduled by time: it is due at the first update of each of its periods
/// [k·T, (k+1)·T), however many updates before it were rejected.
class PeriodicSchedule {
 public:
  explicit PeriodicSchedule(double period_s) : period_s_(period_s) {}
  void reset() { last_ = -1; }
  bool due(double t_s) const { return period_index(t_s, period_s_) != last_; }
  /// Marks the period holding t as served.
  void served(double t_s) { last_ = period_index(t_s, period_s_); }

 private:
  double period_s_;
  long last_ = -1;  ///< index of the last served period (-1: none since reset)
};

/// The last good command of a controller, so that it never emits a non-finite one.
class CommandHold {
 public:
  void reset(double hover_thrust_n) {
    last_ = ControlOutput{};
    last_.command.thrust_n = hover_thrust_n;
    last_.generalized[0] = hover_thrust_n;
  }
  /// The held command, flagged (for a rejected input).
  ControlOutput rejected() const {
    ControlOutput held = last_;
    held.input_rejected = true;
    held.outer_updated = false;
    return held;
  }
  /// A finite output passes (and is remembered); a non-finite one is replaced by the held one, flagged.
  ControlOutput pass(const ControlOutput& out) {
    if (!out.command.allFinite() || !out.generalized.allFinite()) return rejected();
    last_ = out;
    return out;
  }

 private:
  ControlOutput last_;
};

class Controller {
 public:
  virtual ~Controller() = default;
  /// Clears integrators and filters; `estimate` is the state at `t_s` (initialises setpoint filters).
  virtual void reset(const VehicleState& estimate, double t_s) = 0;
  /// The preview the next update at `t_s` wants (the MPC's horizon at its own steps; none otherwise).
  virtual PreviewRequest preview_wanted(double /*t_s*/) const { return {}; }
  /// One step at the controller's rate. `preview` (may be null) holds the setpoints at t + k·dt asked
  /// for by preview_wanted(t); without it a predicting controller extrapolates `setpoint`.
  virtual ControlOutput update(const VehicleState& estimate, const Setpoint& setpoint,
                               const SetpointPreview* preview, double t_s) = 0;
  ControlOutput update(const VehicleState& estimate, const Setpoint& setpoint, double t_s) {
    return update(estimate, setpoint, nullptr, t_s);
  }
  /// What the allocator made of the command the last update returned (called after every allocation).
  /// Controllers with integrators stop them on the saturated channels (conditional integration).
  virtual void allocation_result(const AllocationFeedback& /*feedback*/) {}
  /// Period at which `update` must be called [s].
  virtual double period_s() const = 0;
  virtual std::string name() const = 0;
  /// The loops `update` runs, each timed under `--timing` (control/loop_timer.hpp). A controller that
  /// names none is timed as a whole only.
  virtual std::vector<LoopInfo> loops() const { return {}; }
  /// Attaches a timer to the loops (null: none, the default). The simulator attaches one under `--timing`.
  void set_loop_timer(LoopTimer* timer) { loop_timer_ = timer; }

 protected:
  LoopTimer* loop_timer_ = nullptr;
};

}  // namespace quadtrack
