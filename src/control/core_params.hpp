#pragma once
// What `quadtrack export` writes and the float32 controller loads: the paper cascade's design —
// the H∞ blocks, the MPC's free response, input columns, weights and DARE terminal weight, the prefilter's
// exact discretisation, the rotors' authority — solved here in double, as the firmware core's parameters
// (firmware/core/include/qt_core/blob.hpp), and the blob and C header of them.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <qt_core/blob.hpp>
#include <qt_core/config.h>

#include "control/core_horizons.hpp"
#include "control/underactuated_hinf.hpp"
#include "control/xy_mpc.hpp"
#include "model/actuator.hpp"

namespace quadtrack {

/// The core's parameters for horizons (N2, Nu): one of kCoreHorizons (core_horizons.hpp).
template <int N2, int NU>
using CoreParamsFor = qt_core::Params<double, N2, NU>;
/// The default build's (qt_core/config.h: the paper's N2 = 6, Nu = 3).
using CoreParams = CoreParamsFor<QT_CORE_N2, QT_CORE_NU>;

/// The core's parameters for the paper's cascade on this nominal vehicle, for horizons (N2, Nu) (defined
/// for each pair of kCoreHorizons). Throws std::invalid_argument, naming the key and its value, for what
/// the core cannot fly: horizons other than (N2, Nu), more tilt faces than its build's, periods that are
/// not whole microseconds. `actuator` (rotors mode; may be null): the rotor table the mixer is exported from.
template <int N2, int NU>
CoreParamsFor<N2, NU> core_params_for(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                                      const std::optional<RotorAuthority>& authority, const Actuator* actuator = nullptr);
/// The same for the default build's horizons.
CoreParams core_params(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                       const std::optional<RotorAuthority>& authority, const Actuator* actuator = nullptr);

/// The blob of `p` (float32 values, checksummed).
template <int N2, int NU>
std::vector<std::uint8_t> core_blob(const CoreParamsFor<N2, NU>& p) {
  std::vector<std::uint8_t> out(qt_core::blob_bytes<N2, NU>());
  qt_core::write_blob(p, out.data());
  return out;
}

/// What `quadtrack export` writes, for the horizons the settings ask (outer.horizon_N2, control_horizon_Nu):
/// the blob and the facts export.json states.
struct CoreExport {
  std::vector<std::uint8_t> blob;
  int horizon_N2 = 0, control_horizon_Nu = 0;
  std::int64_t inner_period_us = 0, outer_period_us = 0;
  bool rotor_authority = false, prefilter = false;
};
/// core_params_for at the settings' horizons, as a blob. Throws std::invalid_argument as core_params_for,
/// and for horizons outside kCoreHorizons (naming the keys, the values and the supported pairs).
CoreExport core_export(const VehicleParams& nominal, const InnerParams& inner, const OuterParams& outer,
                       const std::optional<RotorAuthority>& authority, const Actuator* actuator = nullptr);

/// A C header holding the blob as `static const unsigned char <symbol>[]` (aligned to 4), with its size and
/// CRC-32 as macros, for a firmware build that compiles the parameters in. `source` is named in its comment.
std::string core_blob_header(const std::vector<std::uint8_t>& blob, const std::string& symbol, const std::string& source);

}  // namespace quadtrack
