#pragma once
// The mixer: [U1; τ_B] → four rotor thrusts, with the priority the host's allocator gives
// (src/model/actuator.cpp, rotors mode) and autopilot mixers give: the collective first (clamped to the range
// where the zero-torque distribution keeps every rotor inside its limits), then roll/pitch, then yaw, each
// lower-priority part scaled by the largest factor in [0, 1] that keeps every rotor inside its limits.
// f = A⁻¹ [U1; τ_B] with A the rotor table's allocation matrix, exported by the host.
#include <algorithm>
#include <cmath>

#include <Eigen/Core>

namespace qt_core {

template <class S>
struct MixerGains {
  bool enabled = false;  ///< rotors mode with a rotor table (else the flight stack mixes)
  Eigen::Matrix<S, 4, 4> allocation_inverse = Eigen::Matrix<S, 4, 4>::Zero();
  Eigen::Matrix<S, 4, 1> rotor_min = Eigen::Matrix<S, 4, 1>::Zero(), rotor_max = Eigen::Matrix<S, 4, 1>::Zero();
  S collective_min = S(0), collective_max = S(0);
};

template <class S>
struct Mix {
  Eigen::Matrix<S, 4, 1> rotor_thrust_n = Eigen::Matrix<S, 4, 1>::Zero();
  /// The wrench the mix gives its rotors: the collective as clamped and the torques as scaled, [N], [N m];
  /// A f up to what the final clamp takes (at most the slack, mixer_slack, per rotor)
  /// (what a stack whose own power distribution would clip the command is given instead, qt_core_mix_wrench).
  S thrust_n = S(0);
  Eigen::Matrix<S, 3, 1> torque_body_nm = Eigen::Matrix<S, 3, 1>::Zero();
  bool thrust_limited = false, roll_pitch_limited = false, yaw_limited = false;
};

/// The share of a rotor's thrust scale by which a mix may pass a limit and count as rounding rather than
/// saturation: 1e-6, far below any torque a law asks for. At the collective's cap every rotor sits on its
/// limit, and without the slack a torque of 1e-16 N·m scaled to zero and raised roll_pitch_limited on the
/// last bit of a sum, in double and not in float.
constexpr double kMixerRoundingShare = 1e-6;

/// The slack itself: kMixerRoundingShare of the larger of the rotor's range and its limits' magnitudes, so
/// that it stays about 8 float ulps of the numbers compared (≥ 2^-23 · 8 · |limit|) also for a narrow range
/// far from zero; for a range from 0 (every preset) it is 1e-6 of the maximum.
template <class S>
S mixer_slack(S rotor_min, S rotor_max) {
  return S(kMixerRoundingShare) * std::max({rotor_max - rotor_min, std::abs(rotor_max), std::abs(rotor_min)});
}

template <class S>
Mix<S> mix(const MixerGains<S>& g, S thrust_n, const Eigen::Matrix<S, 3, 1>& torque_body_nm) {
  using V4 = Eigen::Matrix<S, 4, 1>;
  Mix<S> out;
  const S upper = g.collective_max > g.collective_min ? g.collective_max : g.collective_min;
  const S u = thrust_n < g.collective_min ? g.collective_min : thrust_n > upper ? upper : thrust_n;
  const V4 base = g.allocation_inverse.col(0) * u;
  // Past a limit by less than the slack: rounding, clamped below (the host's rule). The padded limits once
  // per mix, not per test.
  V4 hi_pad, lo_pad;
  for (int i = 0; i < 4; ++i) {
    const S slack = mixer_slack(g.rotor_min[i], g.rotor_max[i]);
    hi_pad[i] = g.rotor_max[i] + slack, lo_pad[i] = g.rotor_min[i] - slack;
  }
  auto largest_scale = [&](const V4& from, const V4& dir) {
    S s = S(1);
    for (int i = 0; i < 4; ++i) {
      if (dir[i] > S(0) && from[i] + dir[i] > hi_pad[i]) {
        const S r = (g.rotor_max[i] - from[i]) / dir[i];
        s = s < r ? s : (r > S(0) ? r : S(0));
      }
      if (dir[i] < S(0) && from[i] + dir[i] < lo_pad[i]) {
        const S r = (g.rotor_min[i] - from[i]) / dir[i];
        s = s < r ? s : (r > S(0) ? r : S(0));
      }
    }
    return s;
  };
  const V4 roll_pitch = g.allocation_inverse.col(1) * torque_body_nm[0] + g.allocation_inverse.col(2) * torque_body_nm[1];
  const S s_rp = largest_scale(base, roll_pitch);
  const V4 with_rp = base + s_rp * roll_pitch;
  const V4 yaw = g.allocation_inverse.col(3) * torque_body_nm[2];
  const S s_y = largest_scale(with_rp, yaw);
  const V4 f = with_rp + s_y * yaw;
  out.thrust_n = u;
  out.torque_body_nm << s_rp * torque_body_nm[0], s_rp * torque_body_nm[1], s_y * torque_body_nm[2];
  out.thrust_limited = u != thrust_n;
  out.roll_pitch_limited = s_rp < S(1);
  out.yaw_limited = s_y < S(1);
  for (int i = 0; i < 4; ++i)  // rounding only
    out.rotor_thrust_n[i] = f[i] < g.rotor_min[i] ? g.rotor_min[i] : f[i] > g.rotor_max[i] ? g.rotor_max[i] : f[i];
  return out;
}

}  // namespace qt_core
