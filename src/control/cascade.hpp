#pragma once
// The paper's control structure (Fig. 2): "MPCxy + underactuated nonlinear H∞".
//
//   reference ──► virtual vehicle (U1d, u_xd, u_yd) ──► XyMpc every Δt ──► φ_d, θ_d (ZOH)
//        │                                                                 │ prefilter
//        └── z_d, ż_d, z̈_d, ψ_d, ψ̇_d, ψ̈_d ───────────────────────────────►  UnderactuatedHinf at 1/rate
//                                                                           └─► Γ_a = [U1 τ_φ τ_θ τ_ψ]
#include <memory>

#include "control/controller.hpp"
#include "control/prefilter.hpp"
#include "control/underactuated_hinf.hpp"
#include "control/xy_mpc.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {

class UnderactuatedHinfCascade final : public Controller {
 public:
  /// `reference` must outlive the controller. Throws std::invalid_argument if Δt is not a whole
  /// number of inner periods.
  UnderactuatedHinfCascade(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                           const Reference& reference);

  void reset(const VehicleState& s, double t_s) override;
  ControlOutput update(const VehicleState& s, double t_s) override;
  double period_s() const override { return inner_period_s_; }
  std::string name() const override { return "underactuated_hinf"; }

  const UnderactuatedHinf& inner() const { return inner_; }

 private:
  VehicleParams nominal_;
  const Reference& reference_;
  double inner_period_s_;
  int outer_every_;  ///< inner steps per MPC step
  long step_ = 0;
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
