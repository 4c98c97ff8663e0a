// The core's C interface for (N2, Nu) = (15, 5): firmware/core/src/qt_core.cpp itself, compiled here for
// these horizons, inside a namespace of its own and with its C functions renamed (qt_core_init →
// qt_core_init_n15_u5, ...), so that it links beside the default build's qt_core_c. Nothing of the core's
// code is repeated: what a firmware image built with -DQT_CORE_N2=15 -DQT_CORE_NU=5 runs is this file's
// code in float32.
//
// The horizons must be set before any header reads qt_core/config.h; the headers qt_core.cpp includes are
// included here first, at global scope, so that inside the namespace their guards keep them out and only
// qt_core.h (its types) and qt_core.cpp's own code land in it. This file is compiled without the
// precompiled header (src/CMakeLists.txt), which must not define the horizons first.
#define QT_CORE_N2 15
#define QT_CORE_NU 5
#include <stddef.h>
#include <stdint.h>

#include <cstring>
#include <new>

#include <Eigen/LU>

#include <qt_core/blob.hpp>
#include <qt_core/cascade.hpp>

#include "control/core_horizons.hpp"

#ifdef QT_CORE_H
#error "qt_core.h was included before the horizons were set: the (15, 5) interface would be the default build's"
#endif

#define qt_core_init qt_core_init_n15_u5
#define qt_core_reset qt_core_reset_n15_u5
#define qt_core_update qt_core_update_n15_u5
#define qt_core_outer_due qt_core_outer_due_n15_u5
#define qt_core_allocation_result qt_core_allocation_result_n15_u5
#define qt_core_mix qt_core_mix_n15_u5
#define qt_core_mix_wrench qt_core_mix_wrench_n15_u5
#define qt_core_periods qt_core_periods_n15_u5
#define qt_core_rotor_authority qt_core_rotor_authority_n15_u5
#define qt_core_rotor_limits qt_core_rotor_limits_n15_u5
#define qt_core_feedforward_lead_s qt_core_feedforward_lead_s_n15_u5
#define qt_core_last_error qt_core_last_error_n15_u5
#define qt_core_error_string qt_core_error_string_n15_u5
#define qt_core_blob_bytes qt_core_blob_bytes_n15_u5

namespace quadtrack::core_n15_u5 {
#include "../../firmware/core/src/qt_core.cpp"
}  // namespace quadtrack::core_n15_u5

namespace quadtrack {

namespace k = core_n15_u5;
static_assert(sizeof(k::qt_setpoint) == sizeof(float) * CoreSetpoint::packed_floats(15, 5),
              "qt_setpoint (15, 5) is not 12 scalars, 15 preview rows and 5 lead rows of floats");

const CoreCInterface& core_c_interface_n15_u5() {
  static const CoreCInterface api = [] {
    CoreCInterface a;
    a.n2 = 15, a.nu = 5, a.instance_bytes = sizeof(k::qt_core_t);
    a.init = [](void* c, const void* blob, std::size_t n) { return k::qt_core_init(static_cast<k::qt_core_t*>(c), blob, n); };
    a.reset = [](void* c, const void* e) {
      return k::qt_core_reset(static_cast<k::qt_core_t*>(c), static_cast<const k::qt_estimate*>(e));
    };
    a.update = [](void* c, const void* e, const float* s, std::int64_t t, void* out) {
      k::qt_setpoint sp;
      std::memcpy(&sp, s, sizeof sp);
      return k::qt_core_update(static_cast<k::qt_core_t*>(c), static_cast<const k::qt_estimate*>(e), &sp, t,
                               static_cast<k::qt_command*>(out));
    };
    a.outer_due = [](const void* c, std::int64_t t) { return k::qt_core_outer_due(static_cast<const k::qt_core_t*>(c), t); };
    a.allocation_result = [](void* c, std::uint32_t f) { return k::qt_core_allocation_result(static_cast<k::qt_core_t*>(c), f); };
    a.feedforward_lead_s = [](const void* c) { return k::qt_core_feedforward_lead_s(static_cast<const k::qt_core_t*>(c)); };
    a.blob_bytes = [] { return k::qt_core_blob_bytes(); };
    return a;
  }();
  return api;
}

}  // namespace quadtrack
