#pragma once
// The paper's control structure (Fig. 2): "MPCxy + underactuated nonlinear H∞".
//
//   setpoint ──► virtual vehicle (U1d, u_xd, u_yd) ──► XyMpc at t = kΔt ──► φ_d, θ_d (ZOH)
//        │                                                                 │ prefilter
//        └── z_d, ż_d, z̈_d, ψ_d, ψ̇_d, ψ̈_d ───────────────────────────────►  UnderactuatedHinf at 1/rate
//                                                                           └─► Γ_a = [U1 τ_φ τ_θ τ_ψ]
//   τ_B = W(η̂)⁻ᵀ τ_η with the estimated attitude η̂ ──► BodyCommand {U1, τ_B}
//
// The MPC runs at the first update of each period [kΔt, (k+1)Δt): on the grid when the updates are, and
// a rejected sample at kΔt delays that one step to the next good sample without shifting the others.
#include <memory>

#include "control/controller.hpp"
#include "control/prefilter.hpp"
#include "control/underactuated_hinf.hpp"
#include "control/xy_mpc.hpp"

namespace quadtrack {

class UnderactuatedHinfCascade final : public Controller {
 public:
  /// Throws std::invalid_argument if Δt is not a whole number of inner periods.
  UnderactuatedHinfCascade(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer);

  void reset(const VehicleState& s, double t_s) override;
  PreviewRequest preview_wanted(double t_s) const override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  double period_s() const override { return inner_period_s_; }
  std::string name() const override { return "underactuated_hinf"; }

  const UnderactuatedHinf& inner() const { return inner_; }

 private:
  VehicleParams nominal_;
  double inner_period_s_;
  PeriodicSchedule mpc_schedule_;
  UnderactuatedHinf inner_;
  XyMpc outer_;
  SecondOrderPrefilter prefilter_;
  Eigen::Vector2d attitude_target_ = Eigen::Vector2d::Zero();
  bool tilt_clamped_ = false;
  CommandHold hold_;
};

/// Inner steps per outer step; throws std::invalid_argument unless outer_dt is a whole multiple of
/// inner_dt (to 1e-9 relative).
int whole_ratio(double outer_dt_s, double inner_dt_s, const char* what);

}  // namespace quadtrack
