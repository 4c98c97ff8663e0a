#include "control/core_horizons.hpp"

#include <cstring>
#include <sstream>
#include <stdexcept>

#include <qt_core.h>

namespace quadtrack {

// The default build's layouts: what pack() writes for (QT_CORE_N2, QT_CORE_NU) is qt_setpoint's.
static_assert(sizeof(qt_setpoint) == sizeof(float) * CoreSetpoint::packed_floats(QT_CORE_N2, QT_CORE_NU),
              "qt_setpoint is not 12 scalars, N2 preview rows and Nu lead rows of floats");

std::string core_horizons_text() {
  std::ostringstream os;
  for (std::size_t i = 0; i < kCoreHorizons.size(); ++i)
    os << (i ? ", " : "") << "(" << kCoreHorizons[i].first << ", " << kCoreHorizons[i].second << ")";
  return os.str();
}

void check_core_horizons(int n2, int nu) {
  for (const auto& [a, b] : kCoreHorizons)
    if (a == n2 && b == nu) return;
  std::ostringstream os;
  os << "controller.outer.horizon_N2 = " << n2 << ", control_horizon_Nu = " << nu
     << ": the firmware core is built for the (N2, Nu) pairs " << core_horizons_text()
     << " only (firmware/core/include/qt_core/config.h)";
  throw std::invalid_argument(os.str());
}

void CoreSetpoint::pack(int n2, int nu, float* out) const {
  std::size_t k = 0;
  for (float v : position_m) out[k++] = v;
  for (float v : velocity_mps) out[k++] = v;
  for (float v : acceleration_mps2) out[k++] = v;
  out[k++] = yaw_rad, out[k++] = yaw_rate_radps, out[k++] = yaw_acceleration_radps2;
  for (int j = 0; j < n2; ++j)
    for (int i = 0; i < 3; ++i) out[k++] = preview_acceleration_mps2[j][i];
  for (int j = 0; j < nu; ++j)
    for (int i = 0; i < 3; ++i) out[k++] = lead_acceleration_mps2[j][i];
}

const CoreCInterface& core_c_interface(int n2, int nu) {
  check_core_horizons(n2, nu);
  if (n2 == 15 && nu == 5) return core_c_interface_n15_u5();
  return core_c_interface_n6_u3();
}

}  // namespace quadtrack
