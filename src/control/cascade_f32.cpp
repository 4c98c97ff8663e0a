#include "control/cascade_f32.hpp"

#include "control/xy_mpc.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace quadtrack {

qt_estimate core_estimate(const VehicleState& s) {
  qt_estimate e{};
  for (int i = 0; i < 3; ++i) {
    e.position_m[i] = static_cast<float>(s.position_m[i]);
    e.velocity_mps[i] = static_cast<float>(s.velocity_mps[i]);
    e.euler_rad[i] = static_cast<float>(s.euler_rad[i]);
    e.euler_rate_radps[i] = static_cast<float>(s.euler_rate_radps[i]);
  }
  return e;
}

CoreSetpoint core_setpoint(const Setpoint& r, const SetpointPreview* preview, double outer_dt_s, bool with_preview,
                           double lead_s, int n2, int nu) {
  CoreSetpoint sp{};
  for (int i = 0; i < 3; ++i) {
    sp.position_m[i] = static_cast<float>(r.position_m[i]);
    sp.velocity_mps[i] = static_cast<float>(r.velocity_mps[i]);
    sp.acceleration_mps2[i] = static_cast<float>(r.acceleration_mps2[i]);
  }
  sp.yaw_rad = static_cast<float>(r.yaw_rad);
  sp.yaw_rate_radps = static_cast<float>(r.yaw_rate_radps);
  sp.yaw_acceleration_radps2 = static_cast<float>(r.yaw_acceleration_radps2);
  if (!with_preview) return sp;
  for (int j = 0; lead_s > 0 && j < nu && j < kCoreMaxNu; ++j) {  // as MoveConstraints and led_virtual_reference take them
    const Vector3d a = previewed_setpoint(r, preview, j, outer_dt_s).extrapolated(lead_s).acceleration_mps2;
    for (int i = 0; i < 3; ++i) sp.lead_acceleration_mps2[j][i] = static_cast<float>(a[i]);
  }
  for (int j = 1; j < n2 && j < kCoreMaxN2; ++j) {
    const Vector3d a = preview && j < preview->count ? preview->at[static_cast<std::size_t>(j)].acceleration_mps2
                                                     : r.extrapolated(j * outer_dt_s).acceleration_mps2;
    for (int i = 0; i < 3; ++i) sp.preview_acceleration_mps2[j][i] = static_cast<float>(a[i]);
  }
  return sp;
}

ControlOutput control_output(const qt_command& c, const Setpoint& r) {
  ControlOutput out;
  out.command.thrust_n = c.thrust_n;
  out.command.torque_nm = Vector3d(c.torque_body_nm[0], c.torque_body_nm[1], c.torque_body_nm[2]);
  out.generalized << c.generalized[0], c.generalized[1], c.generalized[2], c.generalized[3];
  out.position_ref = r.position_m;
  out.euler_ref = Vector3d(c.euler_ref_rad[0], c.euler_ref_rad[1], c.euler_ref_rad[2]);
  out.euler_ref_unfiltered = Vector3d(c.euler_ref_unfiltered_rad[0], c.euler_ref_unfiltered_rad[1], r.yaw_rad);
  out.has_unfiltered_ref = true;
  out.tilt_clamped = (c.flags & QT_CMD_TILT_CLAMPED) != 0;
  out.outer_updated = (c.flags & QT_CMD_OUTER_UPDATED) != 0;
  if (c.flags & QT_CMD_LAW_FAILURE_PHI) out.law_failure = "|phi| reached pi/2";
  else if (c.flags & QT_CMD_LAW_FAILURE_THETA) out.law_failure = "|theta| reached pi/2";
  return out;
}

std::uint32_t allocation_flags(const AllocationFeedback& fb) {
  return (fb.thrust_limited ? std::uint32_t{QT_ALLOC_THRUST_LIMITED} : 0u) |
         (fb.roll_pitch_limited ? std::uint32_t{QT_ALLOC_ROLL_PITCH_LIMITED} : 0u) |
         (fb.yaw_limited ? std::uint32_t{QT_ALLOC_YAW_LIMITED} : 0u);
}

std::int64_t UnderactuatedHinfF32::microseconds(double t_s) { return std::llround(t_s * 1e6); }

UnderactuatedHinfF32::UnderactuatedHinfF32(const std::vector<std::uint8_t>& blob, double inner_period_s,
                                           double outer_dt_s, double hover_thrust_n, bool rotors, int n2, int nu)
    : api_(core_c_interface(n2, nu)),
      core_(new Block[(api_.instance_bytes + sizeof(Block) - 1) / sizeof(Block)]()),
      inner_period_s_(inner_period_s), outer_dt_s_(outer_dt_s), hover_thrust_n_(hover_thrust_n), rotors_(rotors) {
  const int e = api_.init(core_.get(), blob.data(), blob.size());
  if (e != QT_CORE_OK) throw std::invalid_argument(std::string("firmware core: ") + qt_core_error_string(e));
  hold_.reset(hover_thrust_n_);
}

void UnderactuatedHinfF32::reset(const VehicleState& s, double) {
  const qt_estimate e = core_estimate(s);
  api_.reset(core_.get(), &e);
  hold_.reset(hover_thrust_n_);
}

PreviewRequest UnderactuatedHinfF32::preview_wanted(double t) const {
  if (!std::isfinite(t) || std::abs(t) > 9e12) return {};
  return api_.outer_due(core_.get(), microseconds(t)) == 1 ? PreviewRequest{api_.n2, outer_dt_s_} : PreviewRequest{};
}

void UnderactuatedHinfF32::allocation_result(const AllocationFeedback& fb) {
  if (rotors_) api_.allocation_result(core_.get(), allocation_flags(fb));
}

ControlOutput UnderactuatedHinfF32::update(const VehicleState& s, const Setpoint& r, const SetpointPreview* preview,
                                           double t) {
  // Beyond ±9e12 s the time in microseconds would not fit an int64.
  if (!is_finite(s) || !is_finite(r) || !std::isfinite(t) || std::abs(t) > 9e12) return hold_.rejected();
  const std::int64_t t_us = microseconds(t);
  const qt_estimate e = core_estimate(s);
  const CoreSetpoint sp = core_setpoint(r, preview, outer_dt_s_, api_.outer_due(core_.get(), t_us) == 1,
                                        api_.feedforward_lead_s(core_.get()), api_.n2, api_.nu);
  float packed[CoreSetpoint::packed_floats(kCoreMaxN2, kCoreMaxNu)];
  sp.pack(api_.n2, api_.nu, packed);
  qt_command c{};
  api_.update(core_.get(), &e, packed, t_us, &c);
  if (c.flags & QT_CMD_INPUT_REJECTED) return hold_.rejected();  // e.g. a finite double beyond float32's range
  return hold_.pass(control_output(c, r));
}

}  // namespace quadtrack
