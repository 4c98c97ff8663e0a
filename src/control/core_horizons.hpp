#pragma once
// The MPC horizons the firmware core is built for, and the core's C interface (qt_core.h) at each of them on
// this host. The core's sizes are compile-time (firmware/core/include/qt_core/config.h): a firmware image is
// built for one (N2, Nu) pair; the host compiles the same qt_core.cpp once per supported pair (the default
// build's as the qt_core_c library, the others in core_c_*.cpp under their own symbol names), so that
// `quadtrack export`, `quadtrack pil` and the float32 controller `underactuated_hinf_f32` fly any of them
// through the one C interface.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

namespace quadtrack {

/// The supported (N2, Nu) pairs: the paper's (6, 3) and docs/CONSTRAINED_MPC.md's (15, 5).
inline constexpr std::array<std::pair<int, int>, 2> kCoreHorizons{{{6, 3}, {15, 5}}};
/// The largest N2 and Nu among them (the horizon-independent setpoint's capacity).
inline constexpr int kCoreMaxN2 = 15, kCoreMaxNu = 5;

/// "(6, 3), (15, 5)".
std::string core_horizons_text();
/// Throws std::invalid_argument naming controller.outer.horizon_N2 and control_horizon_Nu, their values and
/// the supported pairs, unless (n2, nu) is one of kCoreHorizons.
void check_core_horizons(int n2, int nu);

/// qt_setpoint for any supported pair: the same fields, the preview and lead rows up to the largest
/// horizons. pack() writes the layout qt_setpoint has in a build for (n2, nu): its 12 scalars, then n2
/// preview rows and nu lead rows of 3 floats (qt_setpoint holds floats only, no padding).
struct CoreSetpoint {
  float position_m[3] = {}, velocity_mps[3] = {}, acceleration_mps2[3] = {};
  float yaw_rad = 0, yaw_rate_radps = 0, yaw_acceleration_radps2 = 0;
  float preview_acceleration_mps2[kCoreMaxN2][3] = {};
  float lead_acceleration_mps2[kCoreMaxNu][3] = {};

  static constexpr std::size_t packed_floats(int n2, int nu) { return 12 + 3 * static_cast<std::size_t>(n2 + nu); }
  /// Writes packed_floats(n2, nu) floats to `out`.
  void pack(int n2, int nu, float* out) const;
};

/// The C interface of a core built for one pair, with its instance and setpoint types erased: `instance`
/// points to instance_bytes of storage aligned to 32 (that build's qt_core_t), `setpoint` to
/// CoreSetpoint::packed_floats(n2, nu) floats; qt_estimate and qt_command do not depend on the horizons.
struct CoreCInterface {
  int n2 = 0, nu = 0;
  std::size_t instance_bytes = 0;
  int (*init)(void* instance, const void* blob, std::size_t bytes) = nullptr;
  int (*reset)(void* instance, const void* estimate) = nullptr;
  int (*update)(void* instance, const void* estimate, const float* setpoint, std::int64_t t_us, void* command) = nullptr;
  int (*outer_due)(const void* instance, std::int64_t t_us) = nullptr;
  int (*allocation_result)(void* instance, std::uint32_t flags) = nullptr;
  float (*feedforward_lead_s)(const void* instance) = nullptr;
  std::size_t (*blob_bytes)() = nullptr;
};

/// The interface for (n2, nu); check_core_horizons' error otherwise.
const CoreCInterface& core_c_interface(int n2, int nu);

/// Each supported pair's interface (core_c_*.cpp).
const CoreCInterface& core_c_interface_n6_u3();
const CoreCInterface& core_c_interface_n15_u5();

}  // namespace quadtrack
