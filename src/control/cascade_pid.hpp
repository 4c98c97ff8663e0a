#pragma once
// `cascade_pid`: the usual autopilot cascade, with PI where PX4 has PID (the D terms are still to come) (PX4's multicopter position and attitude controllers are
// the model), each loop at its own rate:
//   position P (position_rate_hz):  v_sp = v_d + K_p,pos (ξ_d − ξ)
//   velocity PI (position_rate_hz): a_sp = a_d + K_p,vel e_v + K_i,vel ∫e_v (the reference acceleration is
//       the feed-forward), with conditional-integration anti-windup (the integral stops while the thrust
//       vector is limited). PX4's velocity D term is not implemented yet.
//   thrust vector: F = m (a_sp + g e3), tilt-limited; R_d from F and ψ_d; U1 = F · (R e3) (every step)
//   attitude P (attitude_rate_hz): quaternion error q_e = q⁻¹ q_d, ω_sp = 2 K_att sgn(q_e,w) q_e,vec
//       + the yaw-rate feed-forward
//   body-rate PI (rate_hz): τ_B = J (K_p,rate e_ω + K_i,rate ∫e_ω) + ω × J ω (no D term yet),
//   and τ_η = Wᵀ τ_B for the plant interface.
// Gains from one bandwidth (`bandwidth_radps` = the rate loop's ω_r; see docs/COMPARISON.md): rate
// K_p = ω_r, K_i = ω_r²/8; attitude ω_r/4; velocity K_p = ω_r/16, K_i = K_p²/4; position ω_r/64. The
// rule scales with the vehicle because the rate loop is normalised by the inertia J and the velocity loop
// by the mass.
#include <cmath>

#include "control/controller.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {

struct CascadePidParams {
  /// ω_r of the gain rule. Default: the result of compare's tuning protocol for the Table 1 vehicle
  /// (grid point 10·40^(13/24) rad/s; a test checks it is still the protocol's choice).
  double bandwidth_radps = 10.0 * std::pow(40.0, 13.0 / 24.0);  // ≈ 73.75
  double max_tilt_rad = 0.6;
  double velocity_integral_limit_mps2 = 5.0;
  double rate_integral_limit_radps2 = 50.0;
  double position_rate_hz = 100.0, attitude_rate_hz = 250.0, rate_hz = 1000.0;

  void validate() const;
};

class CascadePid final : public Controller {
 public:
  CascadePid(const VehicleParams& nominal, const CascadePidParams& params, const Reference& reference);
  void reset(const VehicleState& s, double t_s) override;
  ControlOutput update(const VehicleState& s, double t_s) override;
  double period_s() const override { return 1.0 / p_.rate_hz; }
  std::string name() const override { return "cascade_pid"; }

 private:
  VehicleParams nominal_;
  CascadePidParams p_;
  const Reference& reference_;
  int pos_every_, att_every_;
  double kp_pos_, kp_vel_, ki_vel_, kp_att_, kp_rate_, ki_rate_;
  long step_ = 0;
  Vector3d vel_integral_ = Vector3d::Zero(), rate_integral_ = Vector3d::Zero();
  Vector3d force_ = Vector3d::Zero(), rate_sp_ = Vector3d::Zero();
  Matrix3d R_d_ = Matrix3d::Identity();
  bool limited_ = false;
  CommandHold hold_;
};

}  // namespace quadtrack
