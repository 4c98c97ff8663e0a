#pragma once
// The paper's control structure (Fig. 2): "MPCxy + underactuated nonlinear H∞".
//
//   setpoint ──► virtual vehicle (U1d, u_xd, u_yd) ──► XyMpc at t = kΔt ──► φ_d, θ_d (ZOH)
//        │                                                                 │ prefilter
//        └── z_d, ż_d, z̈_d, ψ_d, ψ̇_d, ψ̈_d ───────────────────────────────►  UnderactuatedHinf at 1/rate
//                                                                           └─► Γ_a = [U1 τ_φ τ_θ τ_ψ]
//   τ_B = W(η̂)⁻ᵀ τ_η with the estimated attitude η̂ ──► BodyCommand {U1, τ_B}
//
// On rotors (given the rotors' authority) the request is limited before it is mixed
// (limit_to_rotor_authority: thrust range, yaw demand cut to the yaw authority), and the integrators of
// a channel that was limited — by that step or by the allocator — integrate conditionally: the H∞
// integrals on z (thrust), φ and θ (roll/pitch), ψ (yaw); the MPC's ∫x̃, ∫ỹ when the tilt was clamped
// or roll/pitch was limited during its period. Without an authority (the paper's wrench mode) the law is
// exactly the paper's.
//
// The MPC runs at the first update of each period [kΔt, (k+1)Δt): on the grid when the updates are, and
// a rejected sample at kΔt delays that one step to the next good sample without shifting the others.
#include <array>
#include <memory>
#include <optional>

#include "control/controller.hpp"
#include "control/drag_feedforward.hpp"
#include "control/prefilter.hpp"
#include "control/underactuated_hinf.hpp"
#include "control/xy_mpc.hpp"

namespace quadtrack {

class UnderactuatedHinfCascade final : public Controller {
 public:
  /// Throws std::invalid_argument if Δt is not a whole number of inner periods.
  UnderactuatedHinfCascade(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                           std::optional<RotorAuthority> authority = std::nullopt);

  void reset(const VehicleState& s, double t_s) override;
  PreviewRequest preview_wanted(double t_s) const override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  void allocation_result(const AllocationFeedback& feedback) override;
  double period_s() const override { return inner_period_s_; }
  std::string name() const override { return "underactuated_hinf"; }
  std::vector<LoopInfo> loops() const override { return {{"mpc_xy", outer_dt_s_}, {"inner_hinf", inner_period_s_}}; }
  const XyMpc& outer() const { return outer_; }
  /// [z φ θ ψ]: the channels the next inner step integrates conditionally (own limit or the allocator's).
  const std::array<bool, 4>& saturated_channels() const { return saturated_; }
  /// The MPC's ∫x̃, ∫ỹ integrate conditionally at its next step.
  bool outer_saturated() const { return authority_ && (outer_saturated_ || tilt_clamped_); }

  const UnderactuatedHinf& inner() const { return inner_; }
  /// controller.outer.drag_feedforward (the registry sets it): the setpoint and its preview are flown
  /// with the nominal aerodynamics' force fed forward (control/drag_feedforward.hpp); without it, as given.
  void set_drag_feedforward(const DragFeedforward& drag) {
    drag_ = drag;
    if (!drag_preview_) drag_preview_ = std::make_unique<SetpointPreview>();  // here, so that update never allocates
  }

 private:
  VehicleParams nominal_;
  double inner_period_s_;
  double outer_dt_s_;
  PeriodicSchedule mpc_schedule_;
  UnderactuatedHinf inner_;
  XyMpc outer_;
  SecondOrderPrefilter prefilter_;
  bool prefilter_on_ = true;  ///< controller.outer.prefilter
  Eigen::Vector2d attitude_target_ = Eigen::Vector2d::Zero();
  bool tilt_clamped_ = false;
  CommandHold hold_;
  std::optional<RotorAuthority> authority_;
  Matrix3d inertia_;                 ///< the nominal J, for the authority limit
  std::array<bool, 4> saturated_{};  ///< [z φ θ ψ] limited at the last step (own limit or the allocator's)
  bool outer_saturated_ = false;     ///< tilt clamped or roll/pitch limited since the last MPC step
  // ---- controller.outer.attitude_update: inner (control/yaw_tracking.hpp). The MPC's thrust directions u
  // (inside the tilt disk) are prefiltered instead of φ_d, θ_d, and eq. 34 is inverted at every inner step.
  AttitudeUpdate attitude_update_ = AttitudeUpdate::mpc;
  ReferenceThrust reference_thrust_ = ReferenceThrust::hover;  ///< controller.outer.reference_thrust
  double max_tilt_rad_ = 0.6;
  SecondOrderPrefilter direction_filter_;
  Eigen::Vector2d direction_target_ = Eigen::Vector2d::Zero();
  std::optional<DragFeedforward> drag_;
  std::unique_ptr<SetpointPreview> drag_preview_;  ///< the compensated preview (allocated once, with drag_)
};

/// Inner steps per outer step; throws std::invalid_argument unless outer_dt is a whole multiple of
/// inner_dt (to 1e-9 relative).
int whole_ratio(double outer_dt_s, double inner_dt_s, const char* what);

}  // namespace quadtrack
