// The C interface of the firmware core (qt_core.h) over qt_core::Cascade<float>.
#include "qt_core.h"

#include <new>

#include <Eigen/LU>

#include <qt_core/blob.hpp>

namespace {

using Core = qt_core::Cascade<float, QT_CORE_N2, QT_CORE_NU>;
using CoreParams = qt_core::Params<float, QT_CORE_N2, QT_CORE_NU>;
static_assert(sizeof(Core) <= QT_CORE_STATE_BYTES, "QT_CORE_STATE_BYTES is too small for the core's state");
static_assert(alignof(Core) <= 32, "the core's storage is aligned to 32 bytes only");
static_assert(sizeof(CoreParams) <= QT_CORE_PARAMS_BYTES, "QT_CORE_PARAMS_BYTES is too small for the core's parameters");
static_assert(alignof(CoreParams) <= 32, "the parameters' scratch is aligned to 32 bytes only");
static_assert(sizeof(qt_core::Reference<float, QT_CORE_N2>) <= QT_CORE_PARAMS_BYTES, "the update's reference lives in the scratch");

static_assert(QT_CORE_BLOB_BYTES == qt_core::blob_bytes<QT_CORE_N2, QT_CORE_NU>(), "QT_CORE_BLOB_BYTES is not the layout's size");

constexpr uint32_t kInitialised = 0x51544331u;  // "1CTQ": not a value zeroed or random memory holds by chance

Core* core(qt_core_t* c) { return std::launder(reinterpret_cast<Core*>(c->storage)); }
const Core* core(const qt_core_t* c) { return std::launder(reinterpret_cast<const Core*>(c->storage)); }

int fail(qt_core_t* c, int e) {
  if (c) c->last_error = e;
  return e;
}

qt_core::Estimate<float> estimate_of(const qt_estimate& e) {
  qt_core::Estimate<float> x;
  for (int i = 0; i < 3; ++i) {
    x.position_m[i] = e.position_m[i], x.velocity_mps[i] = e.velocity_mps[i];
    x.euler_rad[i] = e.euler_rad[i], x.euler_rate_radps[i] = e.euler_rate_radps[i];
  }
  return x;
}

/// The priority mix of `command` (qt_core_mix, qt_core_mix_wrench), once; *flags (may be null) what it gave up.
int mixed(const qt_core_t* c, const qt_command* command, qt_core::Mix<float>& m, uint32_t* flags) {
  if (!c || !command) return QT_CORE_NULL_ARGUMENT;
  if (c->initialised != kInitialised) return QT_CORE_NOT_INITIALISED;
  const qt_core::MixerGains<float>& g = core(c)->mixer();
  if (!g.enabled) return QT_CORE_NO_MIXER;
  m = qt_core::mix(g, command->thrust_n,
                   qt_core::Vec3<float>(command->torque_body_nm[0], command->torque_body_nm[1], command->torque_body_nm[2]));
  if (flags)
    *flags = (m.thrust_limited ? uint32_t{QT_ALLOC_THRUST_LIMITED} : 0u) |
             (m.roll_pitch_limited ? uint32_t{QT_ALLOC_ROLL_PITCH_LIMITED} : 0u) |
             (m.yaw_limited ? uint32_t{QT_ALLOC_YAW_LIMITED} : 0u);
  return QT_CORE_OK;
}

}  // namespace

extern "C" {

int qt_core_init(qt_core_t* c, const void* blob, size_t n) {
  if (!c) return QT_CORE_NULL_ARGUMENT;
  // Decoded in the instance's scratch, not on the stack (2.3 KB: more than a flight stack's task may have).
  CoreParams& p = *new (c->scratch) CoreParams;
  const qt_core::BlobError e = qt_core::read_blob(static_cast<const uint8_t*>(blob), blob ? n : 0, p);
  // A refused blob changes nothing: an instance that was flying keeps its parameters and state.
  if (e != qt_core::BlobError::ok) return fail(c, static_cast<int>(e));
  Core* k = new (c->storage) Core(p);  // placement into the caller's storage: no heap
  k->reset(qt_core::Estimate<float>{});
  c->initialised = kInitialised;
  c->last_error = QT_CORE_OK;
  return QT_CORE_OK;
}

int qt_core_reset(qt_core_t* c, const qt_estimate* e) {
  if (!c || !e) return fail(c, QT_CORE_NULL_ARGUMENT);
  if (c->initialised != kInitialised) return fail(c, QT_CORE_NOT_INITIALISED);
  core(c)->reset(estimate_of(*e));
  return QT_CORE_OK;
}

int qt_core_update(qt_core_t* c, const qt_estimate* e, const qt_setpoint* s, int64_t t_us, qt_command* out) {
  if (!c || !e || !s || !out) return fail(c, QT_CORE_NULL_ARGUMENT);
  if (c->initialised != kInitialised) return fail(c, QT_CORE_NOT_INITIALISED);
  // The reference in the instance's scratch (free once init has decoded the blob), not on the stack.
  qt_core::Reference<float, QT_CORE_N2>& r = *new (c->scratch) qt_core::Reference<float, QT_CORE_N2>;
  for (int i = 0; i < 3; ++i) {
    r.position_m[i] = s->position_m[i], r.velocity_mps[i] = s->velocity_mps[i];
    r.acceleration_mps2[i] = s->acceleration_mps2[i];
  }
  r.yaw_rad = s->yaw_rad, r.yaw_rate_radps = s->yaw_rate_radps, r.yaw_acceleration_radps2 = s->yaw_acceleration_radps2;
  Core* k = core(c);
  const bool due = k->outer_due(t_us);
  for (int j = 0; j < QT_CORE_N2; ++j)
    for (int i = 0; i < 3; ++i) r.preview_acceleration_mps2[j][i] = due ? s->preview_acceleration_mps2[j][i] : 0.0f;
  for (int j = 0; j < QT_CORE_NU; ++j)
    for (int i = 0; i < 3; ++i) r.lead_acceleration_mps2[j][i] = due ? s->lead_acceleration_mps2[j][i] : 0.0f;
  const qt_core::Command<float> cmd = k->update(estimate_of(*e), r, t_us);
  out->thrust_n = cmd.thrust_n;
  for (int i = 0; i < 3; ++i) out->torque_body_nm[i] = cmd.torque_body_nm[i], out->euler_ref_rad[i] = cmd.euler_ref_rad[i];
  for (int i = 0; i < 4; ++i) out->generalized[i] = cmd.generalized[i];
  out->euler_ref_unfiltered_rad[0] = cmd.euler_ref_unfiltered_rad[0];
  out->euler_ref_unfiltered_rad[1] = cmd.euler_ref_unfiltered_rad[1];
  out->flags = cmd.flags;
  return QT_CORE_OK;
}

int qt_core_outer_due(const qt_core_t* c, int64_t t_us) {
  if (!c || c->initialised != kInitialised) return -1;
  return core(c)->outer_due(t_us) ? 1 : 0;
}

int qt_core_allocation_result(qt_core_t* c, uint32_t f) {
  if (!c) return QT_CORE_NULL_ARGUMENT;
  if (c->initialised != kInitialised) return fail(c, QT_CORE_NOT_INITIALISED);
  core(c)->allocation_result((f & QT_ALLOC_THRUST_LIMITED) != 0, (f & QT_ALLOC_ROLL_PITCH_LIMITED) != 0,
                             (f & QT_ALLOC_YAW_LIMITED) != 0);
  return QT_CORE_OK;
}

int qt_core_mix(const qt_core_t* c, const qt_command* command, float rotor_thrust_n[4], uint32_t* flags) {
  if (!rotor_thrust_n) return QT_CORE_NULL_ARGUMENT;
  qt_core::Mix<float> m;
  if (const int e = mixed(c, command, m, flags); e != QT_CORE_OK) return e;
  for (int i = 0; i < 4; ++i) rotor_thrust_n[i] = m.rotor_thrust_n[i];
  return QT_CORE_OK;
}

int qt_core_mix_wrench(const qt_core_t* c, const qt_command* command, float* thrust_n, float torque_body_nm[3], uint32_t* flags) {
  if (!thrust_n || !torque_body_nm) return QT_CORE_NULL_ARGUMENT;
  qt_core::Mix<float> m;
  if (const int e = mixed(c, command, m, flags); e != QT_CORE_OK) return e;
  *thrust_n = m.thrust_n;
  for (int i = 0; i < 3; ++i) torque_body_nm[i] = m.torque_body_nm[i];
  return QT_CORE_OK;
}

int qt_core_periods(const qt_core_t* c, uint32_t* inner_us, uint32_t* outer_us) {
  if (!c || !inner_us || !outer_us) return QT_CORE_NULL_ARGUMENT;
  if (c->initialised != kInitialised) return QT_CORE_NOT_INITIALISED;
  *inner_us = static_cast<uint32_t>(core(c)->inner_period_us());
  *outer_us = static_cast<uint32_t>(core(c)->outer_period_us());
  return QT_CORE_OK;
}

int qt_core_rotor_authority(const qt_core_t* c, float* thrust_max_n, float torque_max_nm[3]) {
  if (!c || !thrust_max_n || !torque_max_nm) return QT_CORE_NULL_ARGUMENT;
  if (c->initialised != kInitialised) return QT_CORE_NOT_INITIALISED;
  const qt_core::MixerGains<float>& g = core(c)->mixer();
  if (!g.enabled) return QT_CORE_NO_MIXER;
  const Eigen::Matrix4f a = g.allocation_inverse.inverse();  // 4×4: cofactors, no heap
  float most[4];
  for (int r = 0; r < 4; ++r) {
    most[r] = 0.0f;
    for (int j = 0; j < 4; ++j) {
      const float lo = a(r, j) * g.rotor_min[j], hi = a(r, j) * g.rotor_max[j];
      most[r] += lo > hi ? lo : hi;
    }
  }
  *thrust_max_n = most[0];
  for (int i = 0; i < 3; ++i) torque_max_nm[i] = most[i + 1];
  return QT_CORE_OK;
}

int qt_core_rotor_limits(const qt_core_t* c, float rotor_min_n[4], float rotor_max_n[4]) {
  if (!c || !rotor_min_n || !rotor_max_n) return QT_CORE_NULL_ARGUMENT;
  if (c->initialised != kInitialised) return QT_CORE_NOT_INITIALISED;
  const qt_core::MixerGains<float>& g = core(c)->mixer();
  if (!g.enabled) return QT_CORE_NO_MIXER;
  for (int i = 0; i < 4; ++i) rotor_min_n[i] = g.rotor_min[i], rotor_max_n[i] = g.rotor_max[i];
  return QT_CORE_OK;
}

float qt_core_feedforward_lead_s(const qt_core_t* c) {
  if (!c || c->initialised != kInitialised) return -1.0f;
  return core(c)->feedforward_lead_s();
}

int qt_core_last_error(const qt_core_t* c) { return c ? static_cast<int>(c->last_error) : static_cast<int>(QT_CORE_NULL_ARGUMENT); }

const char* qt_core_error_string(int e) {
  switch (e) {
    case QT_CORE_OK: return "ok";
    case QT_CORE_TOO_SHORT: return "the blob is shorter than its header or its stated size";
    case QT_CORE_BAD_MAGIC: return "not a quadtrack parameter blob (bad magic)";
    case QT_CORE_BAD_VERSION: return "a parameter blob of another layout version";
    case QT_CORE_BAD_SIZE: return "the blob's size does not match this build's layout";
    case QT_CORE_BAD_CHECKSUM: return "the blob's CRC-32 does not match: corrupted or edited";
    case QT_CORE_WRONG_HORIZON: return "the blob was exported for other MPC horizons than this build's";
    case QT_CORE_BAD_VALUE: return "the blob holds a value that is not finite, or periods that do not fit the schedule";
    case QT_CORE_BAD_FLAGS: return "the blob sets flags this build does not know";
    case QT_CORE_NOT_INITIALISED: return "qt_core_init has not succeeded on this instance";
    case QT_CORE_NULL_ARGUMENT: return "a null argument";
    case QT_CORE_NO_MIXER: return "the blob has no rotor table (wrench mode): the flight stack mixes";
    default: return "unknown error";
  }
}

size_t qt_core_blob_bytes(void) { return qt_core::blob_bytes<QT_CORE_N2, QT_CORE_NU>(); }

}  // extern "C"
