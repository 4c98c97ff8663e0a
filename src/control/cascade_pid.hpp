#pragma once
// `cascade_pid`: the usual autopilot cascade (PX4's multicopter position and attitude controllers are the
// model), each loop at its own rate:
//   position P (position_rate_hz):  v_sp = v_d + K_pos (ξ_d − ξ)
//   velocity PID (position_rate_hz): a_sp = a_d + K_p e_v + K_i ∫e_v + K_d (a_d − â), per axis, with the
//       reference acceleration as feed-forward, â the low-passed finite difference of the measured
//       velocity, and conditional-integration anti-windup (the integral stops while the thrust vector is
//       tilt-limited)
//   thrust vector: F = m (a_sp + g e3), tilt-limited; R_d from F and ψ_d; U1 = F · (R e3) (every step)
//   attitude P (attitude_rate_hz): quaternion error q_e = q⁻¹ q_d, ω_sp = 2 K_att sgn(q_e,w) q_e,vec
//       + the yaw-rate feed-forward; on rotors q_d's yaw about the thrust axis is first limited to what
//       the yaw authority can brake, 2 K_att sin(|ψ_e'|/2) ≤ √(2 α |ψ_e|) (control/yaw_braking.hpp)
//   on rotors, roll/pitch before thrust: U1 ≤ the largest collective at which the rate loop's τ_B,xy is
//       mixed whole (RotorAuthority::collective_for_torque_n). The plant's mixer serves the collective
//       first; on a vehicle with little thrust margin (quad450 at +40 % mass: 69 % of its rotors' thrust
//       to hover) a falling start asks for nearly all of it and the roll/pitch torque is scaled to almost
//       nothing, the tilt grows and the vehicle falls (the rotor matrix's lemniscate from roll 0.3 and
//       yaw ±3.1 rad). Where τ_xy fits, U1 is untouched.
//   body-rate PID (rate_hz): τ_B = J (K_p e_ω + K_i ∫e_ω − K_d ω̂̇) + ω × J ω, the D term on the low-passed
//       finite difference of the measured rate (on the measurement, as PX4 does, so setpoint steps do not
//       kick it), and τ_η = Wᵀ τ_B for the plant interface.
//
// Gains from one bandwidth ω_r (`bandwidth_radps`; see cascade_pid_gains and docs/COMPARISON.md). Each PID
// loop is treated as an integrator behind a first-order lag τ, 1/(s(τs + 1)) — the velocity loop's lag is
// the attitude loop (horizontal axes) or nothing but the sample hold (vertical), the rate loop's is the
// actuator — and its three gains place the closed-loop poles in a triple pole at the loop's bandwidth
// (triple_pole_pid). Where the lag is too short for that to need a D term, the loop is PI. The rule scales
// with the vehicle because the rate loop is normalised by the inertia J and the velocity loop by the mass.
#include <cmath>
#include <complex>
#include <optional>
#include <vector>

#include "control/controller.hpp"
#include "control/yaw_braking.hpp"

namespace quadtrack {

struct CascadePidParams {
  /// ω_r of the gain rule. Default: the result of compare's tuning protocol for the Table 1 vehicle
  /// (grid point 10·40^(k/24) rad/s; a test checks it is still the protocol's choice).
  double bandwidth_radps = 10.0 * std::pow(40.0, 9.0 / 24.0);  // ≈ 39.88
  double max_tilt_rad = 0.6;
  double velocity_integral_limit_mps2 = 8.0;  ///< 0.8 g: room for a 40 % mass error plus a 1 N force
  double rate_integral_limit_radps2 = 500.0;  ///< the 2 N·m actuator limit over J_xx of Table 1: the integral may use the whole authority
  double position_rate_hz = 100.0, attitude_rate_hz = 250.0, rate_hz = 1000.0;
  /// The actuator lag the rate loop is designed against [s]. The scenario loader defaults it to the
  /// plant's motor time constant in `rotors` mode and to 0 in `wrench` mode.
  double actuator_lag_s = 0.0;
  /// N of the D terms' low-pass, τ_f = 1/(N ω): the filter sits N times above the loop's poles.
  double derivative_filter_ratio = 10.0;

  void validate() const;
};

/// PID gains of one loop: u = K_p e + K_i ∫e + K_d s/(τ_f s + 1) e.
struct PidGains {
  double kp = 0.0, ki = 0.0, kd = 0.0;
  double filter_s = 0.0;  ///< τ_f of the D term's low-pass (0 when K_d = 0)
};

/// Gains for the plant 1/(s(τs + 1)) that make the closed loop τs³ + (1 + K_d)s² + K_p s + K_i (without
/// the D filter) equal τ(s + ω)³: K_d = 3τω − 1, K_p = 3τω², K_i = τω³. That needs 3τω ≥ 1; for a shorter
/// lag the D term is dropped and the gains are those at the boundary, K_p = ω, K_i = ω²/3 (continuous in
/// τ). The D filter sits `filter_ratio` times above the poles, τ_f = 1/(N ω) (default the textbook N = 10).
PidGains triple_pole_pid(double omega_radps, double lag_s, double filter_ratio = 10.0);

/// Closed-loop poles of the design model 1/(s(τs + 1)) under the PID with its D filter: the roots of
/// τ_f τ s⁴ + (τ_f + τ) s³ + (1 + K_d + K_p τ_f) s² + (K_p + K_i τ_f) s + K_i (fewer when τ or τ_f is 0),
/// sorted by real part.
std::vector<std::complex<double>> pid_loop_poles(const PidGains& g, double lag_s);

/// The bandwidth rule's limits, the idea of `quadtrack design`'s pole limit (control/hinf_design.hpp):
/// the rate loop's bandwidth stays within kCascadeLagFraction / T_m of the motor lag T_m and every loop's
/// within kCascadeRateFraction × its own loop rate (ω·Δt ≤ 0.2 for the sampled loop, as the design's).
/// The triple-pole PID compensates the lag in the linear model at any ω T_m, but its lead (K_d = 3τω − 1)
/// is bought with torque: beyond about 0.8/T_m the rate loop of the small and slow-motored presets
/// saturates and diverges (crazyflie2, 72 ms; quad450, 50 ms: docs/ROTOR_FLIGHT.md). At 0.8 the paper's
/// 20 ms rotors allow 40 rad/s, above the tuned default, so the paper vehicle's gains do not change.
inline constexpr double kCascadeLagFraction = 0.8;
inline constexpr double kCascadeRateFraction = 0.2;

/// Every gain of the cascade, from the bandwidth rule, with ω the requested `bandwidth_radps`:
///   rate loop poles at ω_r = min(ω, kCascadeLagFraction/T_m, kCascadeRateFraction·rate_hz),
///       lag = actuator_lag_s + half a rate period;
///   attitude K_att = min(ω/4, ω_r/4, kCascadeRateFraction·attitude_rate_hz);
///   velocity poles at ω_v = min(ω/8, K_att, kCascadeRateFraction·position_rate_hz), lag = 1/K_att + half
///   a position period horizontally (the attitude loop turns the thrust vector), half a position period
///   vertically (thrust acts at once);
///   position K_pos = ω_v/4.
/// Where no limit binds (the paper's wrench mode at the default ω) this is ω_r = ω, K_att = ω/4,
/// ω_v = ω/8: the rule as tuned. A capped rate loop caps the outer loops by the fixed ratios; the velocity
/// loop may then come up to K_att (it is designed against that lag), so that a slow inner loop does not
/// slow the position loop by the full 32:1.
struct CascadePidGains {
  double position = 0.0, attitude = 0.0;
  PidGains velocity_xy, velocity_z, rate;
  double velocity_xy_lag_s = 0.0, velocity_z_lag_s = 0.0, rate_lag_s = 0.0;  ///< the design lags
  double rate_bandwidth_radps = 0.0, velocity_bandwidth_radps = 0.0;             ///< ω_r, ω_v after the limits
};
CascadePidGains cascade_pid_gains(const CascadePidParams& p);

class CascadePid final : public Controller {
 public:
  CascadePid(const VehicleParams& nominal, const CascadePidParams& params);
  void reset(const VehicleState& s, double t_s) override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  double period_s() const override { return 1.0 / p_.rate_hz; }
  std::string name() const override { return "cascade_pid"; }
  std::vector<LoopInfo> loops() const override {
    return {{"position_velocity", 1.0 / p_.position_rate_hz}, {"attitude", 1.0 / p_.attitude_rate_hz}, {"rate", 1.0 / p_.rate_hz}};
  }
  /// With anti-windup on (the registry turns it on for rotor vehicles) the integrators of the channels
  /// the allocator gave up integrate conditionally; off (the paper's wrench mode), the published law.
  void set_allocation_anti_windup(bool on) { anti_windup_ = on; }
  void allocation_result(const AllocationFeedback& fb) override {
    if (anti_windup_) last_allocation_ = fb;
  }
  /// The rotors' authority (the registry sets it in rotors mode): the attitude loop's yaw error is then
  /// limited so that its yaw rate stays within √(2 α |ψ_e|), α = `fraction` of the yaw acceleration at
  /// the commanded thrust (control/yaw_braking.hpp). Without it (the paper's wrench mode) no limit.
  void set_yaw_authority(const RotorAuthority& authority, double fraction = kYawBrakingFraction) {
    yaw_authority_ = authority;
    yaw_braking_fraction_ = fraction;
  }

  const CascadePidGains& gains() const { return g_; }

 private:
  /// R_d with its yaw about the thrust axis limited by the yaw authority (control/yaw_braking.hpp).
  Matrix3d yaw_limited_target(const Matrix3d& R) const;

  VehicleParams nominal_;
  CascadePidParams p_;
  int pos_every_, att_every_;  ///< rate-loop periods per position / attitude period (their nominal steps)
  PeriodicSchedule position_schedule_, attitude_schedule_;  ///< the slower loops, scheduled by time
  CascadePidGains g_;
  Matrix3d J_;                                    // the nominal inertia, diagonal
  Vector3d kp_vel_, ki_vel_, kd_vel_;             // per axis: [xy, xy, z]
  Vector3d vel_integral_cap_;                     // |∫e_v| per axis: the acceleration limit over K_i
  double rate_integral_cap_;                      // |∫e_ω|: the angular-acceleration limit over K_i
  double vel_alpha_, rate_alpha_;  ///< D-filter coefficients per loop sample
  Vector3d vel_integral_ = Vector3d::Zero(), rate_integral_ = Vector3d::Zero();
  Vector3d last_velocity_ = Vector3d::Zero(), accel_est_ = Vector3d::Zero();
  Vector3d last_omega_ = Vector3d::Zero(), omega_dot_est_ = Vector3d::Zero();
  Vector3d force_ = Vector3d::Zero(), rate_sp_ = Vector3d::Zero();
  Matrix3d R_d_ = Matrix3d::Identity();
  bool limited_ = false;
  CommandHold hold_;
  bool anti_windup_ = false;
  AllocationFeedback last_allocation_;
  std::optional<RotorAuthority> yaw_authority_;
  double yaw_braking_fraction_ = kYawBrakingFraction;
};

}  // namespace quadtrack
