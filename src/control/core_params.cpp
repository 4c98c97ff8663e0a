#include "control/core_params.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>


namespace quadtrack {

namespace {

/// A period as whole microseconds, or the reason it is not one.
std::int64_t whole_microseconds(double seconds, const std::string& key, double shown) {
  const double us = seconds * 1e6;
  const double n = std::round(us);
  if (!(n >= 1.0) || n > 2147483647.0 || std::abs(us - n) > 1e-6 * n) {
    std::ostringstream os;
    os << key << " = " << shown << ": the firmware core counts time in whole microseconds, and this period is "
       << us << " us";
    throw std::invalid_argument(os.str());
  }
  return static_cast<std::int64_t>(n);
}

}  // namespace

template <int N2, int NU>
CoreParamsFor<N2, NU> core_params_for(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                                      const std::optional<RotorAuthority>& authority, const Actuator* actuator) {
  outer.validate();
  check_core_horizons(outer.horizon_N2, outer.control_horizon_Nu);
  if (outer.horizon_N2 != N2 || outer.control_horizon_Nu != NU) {
    std::ostringstream os;
    os << "controller.outer.horizon_N2 = " << outer.horizon_N2 << ", control_horizon_Nu = " << outer.control_horizon_Nu
       << ": these parameters are for N2 = " << N2 << ", Nu = " << NU << " (core_export picks the pair)";
    throw std::invalid_argument(os.str());
  }
  if (outer.tilt_faces > QT_CORE_MAX_TILT_FACES) {
    std::ostringstream os;
    os << "controller.outer.tilt_faces = " << outer.tilt_faces << ": the firmware core is built for at most "
       << QT_CORE_MAX_TILT_FACES << " faces (firmware/core/include/qt_core/config.h, QT_CORE_MAX_TILT_FACES)";
    throw std::invalid_argument(os.str());
  }
  if (outer.tilt_handling == TiltHandling::constrained && outer.max_accel_rate_mps3 > 0 && outer.max_accel_rate_mps3 < 0.01) {
    // Δu = rate·Δt/g: 1e-4 at 0.01 m/s³ and Δt = 0.1 s, ten times the float32 QP's feasibility tolerance
    // (qt_core/qp.hpp); below that the rate rows are finer than the QP can hold, and it falls back.
    std::ostringstream os;
    os << "controller.outer.max_accel_rate_mps3 = " << outer.max_accel_rate_mps3
       << ": the firmware core's float32 QP resolves rate limits of 0.01 m/s^3 and more (or 0: none)";
    throw std::invalid_argument(os.str());
  }
  // Settings firmware/core does not implement, refused together (a scenario with several learns of them all at
  // once); the message starts with the first key, at whose line the loader reports it.
  std::string refused;
  const auto refuse = [&](const std::string& why) { refused += (refused.empty() ? "" : "; and ") + why; };
  if (outer.attitude_update != AttitudeUpdate::mpc)
    refuse(std::string("controller.outer.attitude_update = ") + attitude_update_word(outer.attitude_update) +
           ": the firmware core inverts eq. 34 once per MPC step: set controller.outer.attitude_update: mpc");
  if (outer.reference_thrust != ReferenceThrust::hover)
    refuse("controller.outer.reference_thrust = tilted: the firmware core's virtual vehicle flies the paper's U1d = m (g + a_z), "
           "at hover: set controller.outer.reference_thrust: hover");
  if (outer.drag_feedforward)
    refuse("controller.outer.drag_feedforward = true: the firmware core feeds no drag forward: set controller.outer.drag_feedforward: false");
  if (!refused.empty())
    throw std::invalid_argument(refused + " to export or to fly underactuated_hinf_f32 (underactuated_hinf flies "
                                          "these settings)");
  CoreParamsFor<N2, NU> p;
  p.inner_period_us = whole_microseconds(1.0 / inner.rate_hz, "controller.inner.rate_hz", inner.rate_hz);
  p.outer_period_us = whole_microseconds(outer.dt_s, "controller.outer.dt_s", outer.dt_s);
  if (p.outer_period_us % p.inner_period_us != 0) {
    std::ostringstream os;
    os << "controller.outer.dt_s = " << outer.dt_s << ": not a whole number of inner periods (" << p.inner_period_us
       << " us)";
    throw std::invalid_argument(os.str());
  }

  // The inner law: the design's blocks, regrouped as the law evaluates them (control/underactuated_hinf.hpp).
  const HinfDesign d = inner_design(inner);
  qt_core::InnerGains<double>& g = p.inner;
  g.T1 = d.T1, g.T2 = d.T2, g.T3 = d.T3, g.T1_inverse = d.T1.inverse();
  g.P1 = d.S1.transpose() + d.T1, g.P2 = d.S2.transpose() + d.T2, g.P3 = d.S3.transpose() + d.T3;
  g.R_inverse = d.R_inverse;
  g.mass_kg = nominal.mass_kg, g.gravity_mps2 = nominal.gravity_mps2, g.inertia_kgm2 = nominal.inertia_kgm2;
  // No limit is 1e30 (float32 holds it; an infinity would be refused as not finite).
  g.error_limit.setConstant(1e30);
  if (authority) g.error_limit[3] = std::min(1e30, rotor_yaw_error_limit(d, nominal, *authority));

  // The MPC: Φ's blocks A^(i+1), the columns A^k E of a unit input term, the weights (xy_mpc.cpp).
  const Eigen::MatrixXd A = xy_error_model_A(outer.dt_s);
  Eigen::Matrix<double, 6, 2> E = Eigen::Matrix<double, 6, 2>::Zero();
  E(1, 0) = E(4, 1) = 1.0;
  Eigen::Matrix<double, 6, 6> power = Eigen::Matrix<double, 6, 6>::Identity();
  for (int k = 0; k < N2; ++k) {
    p.outer.columns[k] = power * E;
    power = A * power;
    p.outer.phi[k] = power;
  }
  p.outer.Q_diag = outer.Q_diag;
  p.outer.R_diag = outer.R_diag;
  const Eigen::MatrixXd P = terminal_weight(outer.terminal, A,
                                            xy_error_model_B(outer.dt_s, nominal.mass_kg * nominal.gravity_mps2, nominal.mass_kg),
                                            outer.Q_diag, outer.R_diag);
  p.outer.terminal = Eigen::Matrix<double, 6, 6>(outer.Q_diag.asDiagonal()) + P;
  p.outer.input_gain = outer.dt_s / nominal.mass_kg;
  p.outer.dt_s = outer.dt_s;
  p.outer.sin_max_tilt = std::sin(outer.max_tilt_rad);
  p.outer.lead_s = outer.feedforward_lead_s;
  p.outer.small_angle = outer.attitude_inversion == AttitudeInversion::small_angle;
  p.outer.anti_windup_on_limits = outer.anti_windup_on_limits;
  // tilt_handling: constrained — the polygon and the rate limit as MoveConstraints builds them (xy_mpc.cpp).
  p.outer.constrained = outer.tilt_handling == TiltHandling::constrained;
  p.outer.spread = outer.schedule == OuterSchedule::spread;
  if (p.outer.spread && !qt_core::spread_ticks_ok(static_cast<int>(p.outer_period_us / p.inner_period_us), N2)) {
    std::ostringstream os;
    os << "controller.outer.schedule = spread: the MPC's period holds " << p.outer_period_us / p.inner_period_us
       << " inner periods; the firmware core spreads its step over at least "
       << 2 * qt_core::kSpreadMinQpIterations + 4 + qt_core::spread_setup_units(N2);
    throw std::invalid_argument(os.str());
  }
  p.outer.faces = outer.tilt_faces;
  for (int i = 0; i < QT_CORE_MAX_TILT_FACES; ++i) {
    const double a = 2.0 * std::numbers::pi * i / outer.tilt_faces;
    p.outer.normals[i] = i < outer.tilt_faces ? Eigen::Vector2d(std::cos(a), std::sin(a)) : Eigen::Vector2d::Zero();
  }
  p.outer.face_distance = std::sin(outer.max_tilt_rad) * (1.0 - 1e-12) * std::cos(std::numbers::pi / outer.tilt_faces);
  p.outer.rate_step = outer.max_accel_rate_mps3 * outer.dt_s / nominal.gravity_mps2;

  // The prefilter's exact discretisation over one inner period (control/prefilter.cpp).
  const double w = outer.prefilter_bandwidth_radps, h = 1.0 / inner.rate_hz, e = std::exp(-w * h);
  p.prefilter.bandwidth_radps = w;
  p.prefilter.phi << e * (1.0 + w * h), e * h, -e * w * w * h, e * (1.0 - w * h);
  p.prefilter_on = outer.prefilter;

  if (authority) {
    p.authority.enabled = true;
    p.authority.rotor_thrust_min_n = authority->rotor_thrust_min_n;
    p.authority.rotor_thrust_max_n = authority->rotor_thrust_max_n;
    p.authority.drag_to_thrust_m = authority->drag_to_thrust_m;
  }
  if (actuator && actuator->params().mode == ActuatorMode::rotors) {  // the host allocator's priority mixer
    p.mixer.enabled = true;
    p.mixer.allocation_inverse = actuator->allocation_inverse();
    p.mixer.rotor_min = actuator->rotor_thrust_min();
    p.mixer.rotor_max = actuator->rotor_thrust_max();
    p.mixer.collective_min = actuator->collective_range().first;
    p.mixer.collective_max = actuator->collective_range().second;
  }
  // Every value must survive float32: a finite double beyond its range would load as an infinity.
  // A NaN is named as one: it is a failed computation, not a large number.
  bool has_nan = false, too_large = false;
  CoreParamsFor<N2, NU> copy = p;
  qt_core::visit_values(copy, [&](double& v) {
    has_nan |= std::isnan(v);
    too_large |= !std::isnan(v) && !std::isfinite(static_cast<float>(v));
  });
  if (has_nan) throw std::invalid_argument("controller: a value of this design is NaN (its arithmetic failed for these settings)");
  if (too_large) throw std::invalid_argument("controller: a value of this design does not fit float32 (beyond 3.4e38)");
  return p;
}

template CoreParamsFor<6, 3> core_params_for<6, 3>(const VehicleParams&, const InnerParams&, const OuterParams&,
                                                    const std::optional<RotorAuthority>&, const Actuator*);
template CoreParamsFor<15, 5> core_params_for<15, 5>(const VehicleParams&, const InnerParams&, const OuterParams&,
                                                      const std::optional<RotorAuthority>&, const Actuator*);

CoreParams core_params(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                       const std::optional<RotorAuthority>& authority, const Actuator* actuator) {
  return core_params_for<QT_CORE_N2, QT_CORE_NU>(nominal, inner, outer, authority, actuator);
}

namespace {

template <int N2, int NU>
CoreExport export_of(const CoreParamsFor<N2, NU>& p) {
  CoreExport e;
  e.blob = core_blob(p);
  e.horizon_N2 = N2, e.control_horizon_Nu = NU;
  e.inner_period_us = p.inner_period_us, e.outer_period_us = p.outer_period_us;
  e.rotor_authority = p.authority.enabled, e.prefilter = p.prefilter_on;
  return e;
}

}  // namespace

CoreExport core_export(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                       const std::optional<RotorAuthority>& authority, const Actuator* actuator) {
  outer.validate();
  check_core_horizons(outer.horizon_N2, outer.control_horizon_Nu);
  static_assert(kCoreHorizons.size() == 2, "core_export dispatches on each supported pair");
  if (outer.horizon_N2 == 15) return export_of(core_params_for<15, 5>(nominal, inner, outer, authority, actuator));
  return export_of(core_params_for<6, 3>(nominal, inner, outer, authority, actuator));
}

std::string core_blob_header(const std::vector<std::uint8_t>& blob, const std::string& symbol, const std::string& source) {
  std::uint32_t crc = 0;
  if (blob.size() >= 16) std::memcpy(&crc, blob.data() + 12, 4);
  std::ostringstream os;
  std::string guard = symbol;
  for (char& c : guard) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  os << "/* The firmware core's parameter blob (firmware/core/include/qt_core/blob.hpp), written by\n"
     << "   `quadtrack export` from " << source << ". Pass it to qt_core_init. Do not edit:\n"
     << "   qt_core_init checks its CRC-32. */\n"
     << "#ifndef " << guard << "_H\n#define " << guard << "_H\n\n"
     << "#define " << guard << "_BYTES " << blob.size() << "u\n";
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%08Xu", crc);
  os << "#define " << guard << "_CRC32 " << hex << "\n\n"
     << "static const unsigned char " << symbol << "[" << blob.size() << "] __attribute__((aligned(4))) = {";
  for (std::size_t i = 0; i < blob.size(); ++i) {
    if (i % 12 == 0) os << "\n   ";
    std::snprintf(hex, sizeof hex, " 0x%02X,", blob[i]);
    os << hex;
  }
  os << "\n};\n\n#endif\n";
  return os.str();
}

}  // namespace quadtrack
