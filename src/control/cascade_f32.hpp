#pragma once
// The paper's cascade flown by the firmware core in float32: the same qt_core_* C interface
// and parameter blob a flight controller uses (firmware/core/include/qt_core.h), behind the ordinary
// Controller interface, so that every pipeline (run, compare, sweep, the contract tests) can fly it beside
// the double controller `underactuated_hinf`. The host's part is only what a flight stack does around the
// hook: double → float, the time in whole microseconds, and the MPC's preview of reference accelerations.
#include <cstdint>
#include <memory>
#include <vector>

#include <qt_core.h>

#include "control/controller.hpp"
#include "control/core_horizons.hpp"

namespace quadtrack {

/// What a flight stack hands the core: the estimate in float32.
qt_estimate core_estimate(const VehicleState& s);
/// The setpoint in float32 with, when `with_preview`, the reference accelerations over the MPC's horizon
/// of n2 steps (a supported pair's: kCoreHorizons): the preview's, else the setpoint extrapolated (as the
/// double controller takes them); with a lead [s], the accelerations lead_s after each of the nu moves'
/// setpoints by its Taylor series (as the double controller's feedforward).
CoreSetpoint core_setpoint(const Setpoint& r, const SetpointPreview* preview, double outer_dt_s, bool with_preview,
                           double lead_s, int n2, int nu);
/// The core's command as the simulator takes it (the law-failure reasons as the double controller words them).
ControlOutput control_output(const qt_command& c, const Setpoint& r);
/// The allocator's feedback as the core's allocation flags.
std::uint32_t allocation_flags(const AllocationFeedback& feedback);

class UnderactuatedHinfF32 final : public Controller {
 public:
  /// `blob`: from core_blob() for horizons (n2, nu), one of kCoreHorizons (the default build's by default);
  /// throws std::invalid_argument when the pair is not supported or qt_core_init refuses the blob.
  /// `hover_thrust_n`: what the hold gives before the first good update (m g of the nominal model).
  UnderactuatedHinfF32(const std::vector<std::uint8_t>& blob, double inner_period_s, double outer_dt_s,
                       double hover_thrust_n, bool rotors, int n2 = QT_CORE_N2, int nu = QT_CORE_NU);

  void reset(const VehicleState& s, double t_s) override;
  PreviewRequest preview_wanted(double t_s) const override;
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& setpoint, const SetpointPreview* preview,
                       double t_s) override;
  void allocation_result(const AllocationFeedback& feedback) override;
  double period_s() const override { return inner_period_s_; }
  std::string name() const override { return "underactuated_hinf_f32"; }
  std::vector<LoopInfo> loops() const override { return {}; }

  /// The time the core is given: t in whole microseconds (nearest).
  static std::int64_t microseconds(double t_s);

 private:
  /// The core's C interface for the blob's horizons, and its instance (that build's qt_core_t).
  const CoreCInterface& api_;
  struct alignas(32) Block { unsigned char bytes[32]; };
  std::unique_ptr<Block[]> core_;
  double inner_period_s_, outer_dt_s_, hover_thrust_n_;
  bool rotors_;
  CommandHold hold_;
};

}  // namespace quadtrack
