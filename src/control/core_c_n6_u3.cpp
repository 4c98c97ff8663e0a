// The core's C interface for (N2, Nu) = (6, 3): the qt_core_c library, the default build's (qt_core/config.h).
#include <cstring>

#include <qt_core.h>

#include "control/core_horizons.hpp"

static_assert(QT_CORE_N2 == 6 && QT_CORE_NU == 3, "qt_core_c is not the (6, 3) build");

namespace quadtrack {

const CoreCInterface& core_c_interface_n6_u3() {
  static const CoreCInterface api = [] {
    CoreCInterface a;
    a.n2 = QT_CORE_N2, a.nu = QT_CORE_NU, a.instance_bytes = sizeof(qt_core_t);
    a.init = [](void* c, const void* blob, std::size_t n) { return qt_core_init(static_cast<qt_core_t*>(c), blob, n); };
    a.reset = [](void* c, const void* e) { return qt_core_reset(static_cast<qt_core_t*>(c), static_cast<const qt_estimate*>(e)); };
    a.update = [](void* c, const void* e, const float* s, std::int64_t t, void* out) {
      qt_setpoint sp;
      std::memcpy(&sp, s, sizeof sp);  // the packed floats are qt_setpoint's layout (core_horizons.cpp)
      return qt_core_update(static_cast<qt_core_t*>(c), static_cast<const qt_estimate*>(e), &sp, t, static_cast<qt_command*>(out));
    };
    a.outer_due = [](const void* c, std::int64_t t) { return qt_core_outer_due(static_cast<const qt_core_t*>(c), t); };
    a.allocation_result = [](void* c, std::uint32_t f) { return qt_core_allocation_result(static_cast<qt_core_t*>(c), f); };
    a.feedforward_lead_s = [](const void* c) { return qt_core_feedforward_lead_s(static_cast<const qt_core_t*>(c)); };
    a.blob_bytes = [] { return qt_core_blob_bytes(); };
    return a;
  }();
  return api;
}

}  // namespace quadtrack
