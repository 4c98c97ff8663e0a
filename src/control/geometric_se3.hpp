#pragma once
// `geometric_se3`: the tracking controller on SE(3) of T. Lee, M. Leok and N. H. McClamroch, "Geometric
// tracking control of a quadrotor UAV on SE(3)", CDC 2010 (written here with z up):
//   e_x = ξ − ξ_d,  e_v = ξ̇ − ξ̇_d
//   F   = −k_x e_x − k_v e_v − k_i ∫e_x + m g e3 + m ξ̈_d,      U1 = F · R e3
//   R_d from b3_d = F/‖F‖ and ψ_d (control/thrust_attitude.hpp)
//   e_R = ½ vee(R_dᵀR − RᵀR_d),  e_Ω = Ω − Rᵀ R_d Ω_d
//   τ_B = J (−k_R e_R − k_Ω e_Ω) + Ω × JΩ − J (Ω̂ Rᵀ R_d Ω_d − Rᵀ R_d Ω̇_d)
// The attitude gains are normalised by J and the position gains by m, so one set scales across vehicles.
// Ω_d and Ω̇_d are the feed-forward terms: computed from the reference (F's feed-forward part m ξ̈_d and
// its derivatives m ξ⃛_d, m ξ⁗_d, and ψ_d's), by central differences of R_d along them; the feedback
// part of Ḟ is left out, as implementations usually do. The integral term k_i is our extension
// for sustained disturbances (the original has none; k_i = 0 recovers it), with its state clamped.
// Gains from bandwidths: attitude k_R = ω_a², k_Ω = 2 ω_a; position k_x = m ω_p², k_v = 2 m ω_p,
// k_i = m ω_p³ / 4 (the closed loop's integral pole at about ω_p/4), each bandwidth first limited by the
// motor lag and the loop rate (geometric_se3_gains).
// On rotors e_R is taken against R_d with its yaw about the thrust axis limited to what the yaw
// authority can brake (control/yaw_braking.hpp): the P part asks for the rate (k_R/k_Ω) e_R, at a pure
// yaw error ψ of size (k_R/k_Ω) sin|ψ|, and beyond √(2 α |ψ_e|) the yaw error is cut to where it equals it.
// Also on rotors, roll/pitch before thrust: U1 ≤ the largest collective at which τ_B,xy is mixed whole
// (RotorAuthority::collective_for_torque_n; the reason is cascade_pid.hpp's).
#include <cmath>

#include <optional>

#include "control/controller.hpp"
#include "control/drag_feedforward.hpp"
#include "control/yaw_braking.hpp"

namespace quadtrack {

struct GeometricSe3Params {
  /// ω_a and ω_p = ω_a/12. Default: the result of compare's tuning protocol for the Table 1 vehicle (grid
  /// point 10·40^(8/24) rad/s; a test checks it is still the protocol's choice).
  double attitude_bandwidth_radps = 10.0 * std::pow(40.0, 8.0 / 24.0);         // ≈ 34.2
  double position_bandwidth_radps = 10.0 * std::pow(40.0, 8.0 / 24.0) / 12.0;  // ≈ 2.85
  bool integral = true;                    ///< the k_i extension
  double integral_limit_n = 5.0;           ///< |k_i ∫e_x| per axis
  double rate_hz = 1000.0;
  bool drag_feedforward = false;  ///< the nominal aerodynamics' force fed forward (control/drag_feedforward.hpp)
  /// The motor lag T_m the bandwidths are limited against [s]; 0: none. Not a scenario key: the controller
  /// registry sets it to the plant's motor time constant in `rotors` mode (as the loader does for
  /// cascade_pid's actuator_lag_s) and leaves 0 in `wrench` mode.
  double actuator_lag_s = 0.0;

  void validate() const;
};

/// The bandwidth rule's limits, the idea of `quadtrack design`'s pole limit (control/hinf_design.hpp).
/// The attitude loop is a PD on a double integrator behind the motor lag T_m, L(s) = ω_a²(1 + 2s/ω_a) /
/// (s²(T_m s + 1)): it is unstable at ω_a T_m = 2 and keeps about 26° of phase margin at 0.7 (nominal
/// inertia; the rotor scenarios' +40 % inertia adds to it). Below about 0.6 the crazyflie2 preset is
/// too slow to settle its matrix and above 0.7 the quad450 (50 ms, little authority) diverges
/// (docs/ROTOR_FLIGHT.md); at 0.7 the paper's 20 ms rotors allow 35 rad/s, above the tuned default.
inline constexpr double kSe3LagFraction = 0.7;
/// ω·Δt ≤ 0.2 for the sampled loop, as `quadtrack design`'s rate fraction.
inline constexpr double kSe3RateFraction = 0.2;
/// The position loop at least this factor below the attitude loop: the attitude loop's lag seen by the
/// position loop is about 2/ω_a, so the position PD keeps ≈ 34° of phase margin at 4 (the rule above
/// with ω_p·2/ω_a = 0.5). The tuning protocol's 12:1 is inside it, so it binds only where ω_a is capped
/// or a scenario sets a fast position loop over a slow attitude loop.
inline constexpr double kSe3PositionRatio = 4.0;

/// The law's gains from the two bandwidths, each limited first:
///   ω_a' = min(ω_a, kSe3LagFraction/T_m, kSe3RateFraction·rate_hz),  ω_p' = min(ω_p, ω_a'/kSe3PositionRatio);
/// k_x = m ω_p'², k_v = 2 m ω_p', k_i = m ω_p'³/4 (0 without the integral), and, normalised by J,
/// k_R = ω_a'², k_Ω = 2 ω_a'. With no motor lag (the paper's wrench mode) and the defaults no limit binds.
struct GeometricSe3Gains {
  double kx = 0, kv = 0, ki = 0, kR = 0, kW = 0;
  double attitude_bandwidth_radps = 0, position_bandwidth_radps = 0;  ///< ω_a', ω_p' after the limits
};
GeometricSe3Gains geometric_se3_gains(const VehicleParams& nominal, const GeometricSe3Params& p);

class GeometricSe3 final : public Controller {
 public:
  GeometricSe3(const VehicleParams& nominal, const GeometricSe3Params& params);
  void reset(const VehicleState& s, double t_s) override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  double period_s() const override { return 1.0 / p_.rate_hz; }
  std::string name() const override { return "geometric_se3"; }
  /// With anti-windup on (the registry turns it on for rotor vehicles) the integrators of the channels
  /// the allocator gave up integrate conditionally; off (the paper's wrench mode), the published law.
  void set_allocation_anti_windup(bool on) { anti_windup_ = on; }
  void allocation_result(const AllocationFeedback& fb) override {
    if (anti_windup_) last_allocation_ = fb;
  }
  /// controller.geometric_se3.drag_feedforward (the registry sets it): the setpoint is flown with the
  /// nominal aerodynamics' force fed forward (control/drag_feedforward.hpp); without it, as given.
  void set_drag_feedforward(const DragFeedforward& drag) { drag_ = drag; }
  /// The rotors' authority (the registry sets it in rotors mode): R_d's yaw is then limited as above with
  /// α = `fraction` of the yaw acceleration at the commanded thrust. Without it (the paper's wrench mode)
  /// the law is the published one.
  void set_yaw_authority(const RotorAuthority& authority, double fraction = kYawBrakingFraction) {
    yaw_authority_ = authority;
    yaw_braking_fraction_ = fraction;
  }

 private:
  VehicleParams nominal_;
  GeometricSe3Params p_;
  Matrix3d J_;                     // the nominal inertia, diagonal
  double kx_, kv_, ki_, kR_, kW_;  // geometric_se3_gains
  Vector3d integral_ = Vector3d::Zero();
  CommandHold hold_;
  bool anti_windup_ = false;
  AllocationFeedback last_allocation_;
  std::optional<RotorAuthority> yaw_authority_;
  double yaw_braking_fraction_ = kYawBrakingFraction;
  std::optional<DragFeedforward> drag_;
};

}  // namespace quadtrack
