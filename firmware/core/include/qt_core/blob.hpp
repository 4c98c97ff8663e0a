#pragma once
// The parameter blob: what the host solves offline (`quadtrack export`), as the core loads it at init.
// Little-endian, 4-byte words:
//
//   0  magic 'QTCB'   4  version (kBlobVersion)   8  size in bytes   12  CRC-32 of bytes [16, size)
//   16 N2   20 NU   24 flags   28 inner period [µs]   32 outer period [µs]   36 number of float32 values
//   40 the float32 values, in the order of visit_values()
//
// CRC-32 is the IEEE 802.3 one (reflected polynomial 0xEDB88320, as zlib's crc32), computed bit by bit: no
// table in flash. The core refuses a blob whose magic, version, size, checksum or horizons differ from its
// build, and one whose values are not finite or make no sense (a mass ≤ 0, a tilt limit outside (0, π/2),
// a Δt other than the header's outer period, a period that does not fit the schedule, ...).
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <qt_core/cascade.hpp>

namespace qt_core {

constexpr uint32_t kBlobMagic = 0x42435451u;  // "QTCB" read as a little-endian word
constexpr uint32_t kBlobVersion = 4;  // 2: the constrained MPC's polygon and rate limit; 3: the mixer; 4: the feedforward lead
constexpr size_t kBlobHeaderBytes = 40;

enum BlobFlags : uint32_t {
  kPrefilterOn = 1u << 0,
  kSmallAngle = 1u << 1,
  kAntiWindupOnLimits = 1u << 2,
  kAuthority = 1u << 3,
  kConstrained = 1u << 4,  ///< tilt_handling: constrained
  kMixer = 1u << 5,        ///< the rotor table's mixer (rotors mode)
  kSpread = 1u << 6,       ///< schedule: spread (the MPC's step solved over the period before its instant)
};

enum class BlobError : int {
  ok = 0,
  too_short = 1,     ///< shorter than its header or than the size it states
  bad_magic = 2,
  bad_version = 3,
  bad_size = 4,      ///< the stated size or value count does not match this build's layout
  bad_checksum = 5,
  wrong_horizon = 6, ///< N2 or NU differ from the build's (qt_core/config.h)
  bad_value = 7,     ///< a value not finite, a period ≤ 0, or Δt not a whole number of inner periods
  bad_flags = 8,
};

inline uint32_t crc32(const uint8_t* data, size_t n) {
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    c ^= data[i];
    for (int k = 0; k < 8; ++k) c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
  }
  return ~c;
}

/// Calls f(value&) on every scalar of the blob's values, in their order (one list for writer and reader).
template <class S, int N2, int NU, class F>
void visit_values(Params<S, N2, NU>& p, F&& f) {
  auto all = [&](auto& m) {
    for (int i = 0; i < m.size(); ++i) f(m.data()[i]);  // column-major
  };
  InnerGains<S>& g = p.inner;
  all(g.T1), all(g.T2), all(g.T3), all(g.T1_inverse), all(g.P1), all(g.P2), all(g.P3), all(g.R_inverse);
  f(g.mass_kg), f(g.gravity_mps2), all(g.inertia_kgm2), all(g.error_limit);
  OuterGains<S, N2>& o = p.outer;
  for (int i = 0; i < N2; ++i) all(o.phi[i]);
  for (int i = 0; i < N2; ++i) all(o.columns[i]);
  all(o.Q_diag), all(o.terminal), all(o.R_diag);
  f(o.input_gain), f(o.dt_s), f(o.sin_max_tilt), f(o.lead_s);
  f(p.prefilter.bandwidth_radps), all(p.prefilter.phi);
  f(p.authority.rotor_thrust_min_n), f(p.authority.rotor_thrust_max_n), f(p.authority.drag_to_thrust_m);
  S faces = S(o.faces);
  f(faces);
  o.faces = static_cast<int>(faces);
  for (int i = 0; i < QT_CORE_MAX_TILT_FACES; ++i) all(o.normals[i]);
  f(o.face_distance), f(o.rate_step);
  all(p.mixer.allocation_inverse), all(p.mixer.rotor_min), all(p.mixer.rotor_max);
  f(p.mixer.collective_min), f(p.mixer.collective_max);
}

template <int N2, int NU>
constexpr size_t blob_value_count() {
  return 8 * 16 + 2 + 3 + 4 + N2 * 36 + N2 * 12 + 6 + 36 + 2 + 4 + 1 + 4 + 3 + 1 + 2 * QT_CORE_MAX_TILT_FACES + 2 + 26;
}

template <int N2, int NU>
constexpr size_t blob_bytes() {
  return kBlobHeaderBytes + 4 * blob_value_count<N2, NU>();
}

namespace detail {
inline void put32(uint8_t* at, uint32_t v) { memcpy(at, &v, 4); }
inline uint32_t get32(const uint8_t* at) {
  uint32_t v;
  memcpy(&v, at, 4);
  return v;
}
}  // namespace detail

/// Writes the blob of `p` (any scalar; stored as float32) into out[blob_bytes<N2, NU>()].
template <class S, int N2, int NU>
void write_blob(Params<S, N2, NU> p, uint8_t* out) {
  using detail::put32;
  const uint32_t flags = (p.prefilter_on ? kPrefilterOn : 0u) | (p.outer.small_angle ? kSmallAngle : 0u) |
                         (p.outer.anti_windup_on_limits ? kAntiWindupOnLimits : 0u) |
                         (p.authority.enabled ? kAuthority : 0u) | (p.outer.constrained ? kConstrained : 0u) |
                         (p.mixer.enabled ? kMixer : 0u) | (p.outer.spread ? kSpread : 0u);
  put32(out + 0, kBlobMagic), put32(out + 4, kBlobVersion), put32(out + 8, uint32_t(blob_bytes<N2, NU>()));
  put32(out + 16, N2), put32(out + 20, NU), put32(out + 24, flags);
  put32(out + 28, uint32_t(p.inner_period_us)), put32(out + 32, uint32_t(p.outer_period_us));
  put32(out + 36, uint32_t(blob_value_count<N2, NU>()));
  uint8_t* at = out + kBlobHeaderBytes;
  visit_values(p, [&](S& v) {
    const float f = static_cast<float>(v);
    memcpy(at, &f, 4);
    at += 4;
  });
  put32(out + 12, crc32(out + 16, blob_bytes<N2, NU>() - 16));
}

/// Reads a blob into `p`; anything but BlobError::ok leaves `p` unspecified.
template <class S, int N2, int NU>
BlobError read_blob(const uint8_t* blob, size_t n, Params<S, N2, NU>& p) {
  using detail::get32;
  if (blob == nullptr || n < kBlobHeaderBytes) return BlobError::too_short;
  if (get32(blob) != kBlobMagic) return BlobError::bad_magic;
  if (get32(blob + 4) != kBlobVersion) return BlobError::bad_version;
  const uint32_t size = get32(blob + 8);
  if (size > n) return BlobError::too_short;
  if (size < n) return BlobError::bad_size;  // bytes beyond the stated size: not this blob
  if (size != blob_bytes<N2, NU>() || get32(blob + 36) != blob_value_count<N2, NU>()) {
    // The horizons say why the size differs when they are what differs.
    if (size >= kBlobHeaderBytes && (get32(blob + 16) != uint32_t(N2) || get32(blob + 20) != uint32_t(NU)))
      return crc32(blob + 16, size - 16) == get32(blob + 12) ? BlobError::wrong_horizon : BlobError::bad_checksum;
    return BlobError::bad_size;
  }
  if (crc32(blob + 16, size - 16) != get32(blob + 12)) return BlobError::bad_checksum;
  if (get32(blob + 16) != uint32_t(N2) || get32(blob + 20) != uint32_t(NU)) return BlobError::wrong_horizon;
  const uint32_t flags = get32(blob + 24);
  if (flags & ~uint32_t(kPrefilterOn | kSmallAngle | kAntiWindupOnLimits | kAuthority | kConstrained | kMixer | kSpread))
    return BlobError::bad_flags;
  p.prefilter_on = (flags & kPrefilterOn) != 0;
  p.outer.small_angle = (flags & kSmallAngle) != 0;
  p.outer.anti_windup_on_limits = (flags & kAntiWindupOnLimits) != 0;
  p.authority.enabled = (flags & kAuthority) != 0;
  p.outer.constrained = (flags & kConstrained) != 0;
  p.mixer.enabled = (flags & kMixer) != 0;
  p.outer.spread = (flags & kSpread) != 0;
  p.inner_period_us = get32(blob + 28);
  p.outer_period_us = get32(blob + 32);
  if (p.inner_period_us <= 0 || p.outer_period_us <= 0 || p.outer_period_us % p.inner_period_us != 0 ||
      p.inner_period_us > 0x7FFFFFFF || p.outer_period_us > 0x7FFFFFFF)
    return BlobError::bad_value;
  // spread: the period must hold the step's work (spread_qp_iteration_limit); a ratio beyond int is refused.
  if (p.outer.spread && (p.outer_period_us / p.inner_period_us > 0x7FFFFFFF ||
                         !spread_ticks_ok(static_cast<int>(p.outer_period_us / p.inner_period_us), N2)))
    return BlobError::bad_value;
  const uint8_t* at = blob + kBlobHeaderBytes;
  bool finite = true;
  // The tilt polygon's face count travels as a float: it must be a whole number in [3, max].
  const size_t faces_at = kBlobHeaderBytes + 4 * (blob_value_count<N2, NU>() - 26 - 3 - 2 * QT_CORE_MAX_TILT_FACES);
  float faces;
  memcpy(&faces, blob + faces_at, 4);
  if (!(faces >= 3.0f && faces <= float(QT_CORE_MAX_TILT_FACES) && faces == float(int(faces)))) return BlobError::bad_value;
  visit_values(p, [&](S& v) {
    float f;
    memcpy(&f, at, 4);
    at += 4;
    finite &= std::isfinite(f);
    v = S(f);
  });
  if (!finite) return BlobError::bad_value;
  // What the values mean, checked too (a blob whose CRC was recomputed over an edit must still make sense).
  const InnerGains<S>& g = p.inner;
  const OuterGains<S, N2>& o = p.outer;
  const S dt_us = o.dt_s * S(1e6), period = S(p.outer_period_us);
  bool sane = std::isnormal(g.mass_kg) && g.mass_kg > S(0) && g.gravity_mps2 > S(0) && o.input_gain > S(0) &&
              o.sin_max_tilt > S(0) && o.sin_max_tilt < S(1) && o.face_distance > S(0) &&
              o.face_distance <= o.sin_max_tilt && o.rate_step >= S(0) && p.prefilter.bandwidth_radps > S(0) &&
              o.lead_s >= S(0) && o.lead_s <= S(1) &&
              std::abs(dt_us - period) <= S(1e-3) * period;  // Δt as the header's period says
  for (int i = 0; i < 3; ++i) sane &= g.inertia_kgm2[i] > S(0);
  for (int i = 0; i < 4; ++i) sane &= g.error_limit[i] > S(0);
  if (p.authority.enabled)
    sane &= p.authority.rotor_thrust_min_n >= S(0) && p.authority.rotor_thrust_max_n > p.authority.rotor_thrust_min_n &&
            p.authority.drag_to_thrust_m >= S(0);
  if (p.mixer.enabled) {
    sane &= p.mixer.collective_max >= p.mixer.collective_min;
    for (int i = 0; i < 4; ++i) sane &= p.mixer.rotor_max[i] > p.mixer.rotor_min[i];
  }
  if (!sane) return BlobError::bad_value;
  return BlobError::ok;
}

}  // namespace qt_core
