#pragma once
// The paper's control structure (Fig. 2) as firmware-grade code: "MPCxy + underactuated nonlinear H∞",
// the same schedule and flags as the double controller (src/control/cascade.hpp), templated on the scalar,
// no heap, no exceptions, no I/O.
//
//   setpoint ─► virtual vehicle (U1d, u_xd, u_yd) ─► XyMpc at the first update of each Δt ─► φ_d, θ_d
//                                                       prefilter ◄─────────────────────────────┘
//   z_d, ψ_d and their rates ─────────────────────► InnerLaw at every update ─► [U1 τ_η]
//   on rotors: limited to the rotors' authority; τ_B = W(η̂)⁻ᵀ τ_η
//
// Time is counted in whole microseconds (an int64), so that the MPC's period index is exact on a processor
// without a double unit: the MPC runs at the first update whose t_us / outer_period_us differs from the
// last one served.
#include <stdint.h>

#include <qt_core/inner.hpp>
#include <qt_core/mixer.hpp>
#include <qt_core/outer.hpp>

namespace qt_core {

/// The rotors' authority (rotors mode): the collective range and the yaw reaction per unit thrust.
template <class S>
struct Authority {
  bool enabled = false;  ///< false: the paper's wrench mode, the paper's law
  S rotor_thrust_min_n = S(0), rotor_thrust_max_n = S(0), drag_to_thrust_m = S(0);
  S thrust_min_n() const { return S(4) * rotor_thrust_min_n; }
  S thrust_max_n() const { return S(4) * rotor_thrust_max_n; }
  /// c·min(U1 − 4 f_min, 4 f_max − U1), ≥ 0, at U1 clamped into the collective range.
  S yaw_torque_max_nm(S thrust_n) const {
    const S u = thrust_n < thrust_min_n() ? thrust_min_n() : thrust_n > thrust_max_n() ? thrust_max_n() : thrust_n;
    const S m = (u - thrust_min_n()) < (thrust_max_n() - u) ? (u - thrust_min_n()) : (thrust_max_n() - u);
    return drag_to_thrust_m * (m > S(0) ? m : S(0));
  }
};

/// Everything the core is loaded with (the parameter blob, qt_core/blob.hpp).
template <class S, int N2, int NU>
struct Params {
  InnerGains<S> inner;
  OuterGains<S, N2> outer;
  PrefilterGains<S> prefilter;
  bool prefilter_on = true;
  Authority<S> authority;
  MixerGains<S> mixer;
  int64_t inner_period_us = 1000, outer_period_us = 100000;
};

template <class S>
struct Estimate {
  Vec3<S> position_m = Vec3<S>::Zero(), velocity_mps = Vec3<S>::Zero();
  Vec3<S> euler_rad = Vec3<S>::Zero(), euler_rate_radps = Vec3<S>::Zero();
};

/// The setpoint at t and, for the MPC, the reference acceleration at t + jΔt (j = 1..N2−1; entry 0 is
/// not read: the setpoint's own acceleration is U1d(k)).
template <class S, int N2>
struct Reference {
  Vec3<S> position_m = Vec3<S>::Zero(), velocity_mps = Vec3<S>::Zero(), acceleration_mps2 = Vec3<S>::Zero();
  S yaw_rad = S(0), yaw_rate_radps = S(0), yaw_acceleration_radps2 = S(0);
  Vec3<S> preview_acceleration_mps2[N2];
  /// With a feedforward lead: the reference acceleration at t + jΔt + lead for j = 0..NU−1 (the cascade's
  /// control horizon, NU ≤ N2; the entries after it and, without a lead, all are not read).
  Vec3<S> lead_acceleration_mps2[N2];
};

enum Flags : uint32_t {
  kOuterUpdated = 1u << 0,    ///< the MPC ran at this update
  kTiltClamped = 1u << 1,     ///< the MPC's request was scaled into the tilt limit
  kInputRejected = 1u << 2,   ///< non-finite input (or result): the last good command is held
  kLawFailurePhi = 1u << 3,   ///< |φ̂| reached π/2: the Euler-angle law cannot go on
  kLawFailureTheta = 1u << 4, ///< |θ̂| reached π/2
  kThrustLimited = 1u << 5,   ///< U1 clamped to the rotors' collective range
  kYawLimited = 1u << 6,      ///< the yaw demand cut to the yaw authority
  kOuterLate = 1u << 7,       ///< schedule: spread: the MPC's step for this instant had not ended; its fallback flew
};

template <class S>
struct Command {
  S thrust_n = S(0);
  Vec3<S> torque_body_nm = Vec3<S>::Zero();  ///< τ_B = W(η̂)⁻ᵀ τ_η
  Vec4<S> generalized = Vec4<S>::Zero();     ///< [U1 τ_η]
  Vec3<S> euler_ref_rad = Vec3<S>::Zero();   ///< [φ_d θ_d ψ_d] given to the attitude loop (prefiltered)
  Vec2<S> euler_ref_unfiltered_rad = Vec2<S>::Zero();  ///< the MPC's own φ_d, θ_d
  uint32_t flags = 0;
};

/// The index of the period of length period_us holding t_us (floor, also for t < 0): the MPC's schedule.
inline int64_t period_index(int64_t t_us, int64_t period_us) {
  const int64_t q = t_us / period_us;
  return (t_us % period_us != 0 && t_us < 0) ? q - 1 : q;
}

template <class S> inline bool all_finite(const Vec3<S>& v) {
  return std::isfinite(v.x()) && std::isfinite(v.y()) && std::isfinite(v.z());
}

template <class S, int N2, int NU>
class Cascade {
 public:
  Cascade() = default;
  explicit Cascade(const Params<S, N2, NU>& p)
      : authority_(p.authority), mixer_(p.mixer), prefilter_on_(p.prefilter_on), inner_period_us_(p.inner_period_us), outer_period_us_(p.outer_period_us), inner_(p.inner),
        outer_(p.outer), prefilter_(p.prefilter), inner_dt_(S(p.inner_period_us) * S(1e-6)), lead_s_(p.outer.lead_s) {
    outer_.set_spread_ticks(static_cast<int>(p.outer_period_us / p.inner_period_us));
  }

  void reset(const Estimate<S>& e) {
    inner_.reset();
    outer_.reset();
    last_period_ = kNone;
    target_ = e.euler_rad.template head<2>();
    prefilter_.reset(target_);
    tilt_clamped_ = outer_saturated_ = false;
    for (bool& b : saturated_) b = false;
    held_ = Command<S>{};
    held_.thrust_n = held_.generalized[0] = inner_.gains().mass_kg * inner_.gains().gravity_mps2;
  }

  /// Whether the update at t_us runs the MPC (and so reads the preview).
  bool outer_due(int64_t t_us) const { return period(t_us) != last_period_; }

  Command<S> update(const Estimate<S>& e, const Reference<S, N2>& r, int64_t t_us) {
    if (!finite(e) || !finite(r)) return rejected();
    Command<S> out;
    // What an MPC step commits, kept (in the instance, off the stack) so that a rejection by the inner law
    // below undoes it: a rejected update leaves the controller as it was, and the MPC runs again at the
    // next one.
    undo_.outer = outer_.state();
    undo_.target = target_;
    undo_.clamped = tilt_clamped_, undo_.saturated = outer_saturated_;
    undo_.period = last_period_;
    if (outer_due(t_us)) {
      if (!outer_instant(e, r, t_us, out.flags)) return rejected();  // nothing committed: the MPC runs again at the next update
    } else if (outer_.spread()) {
      outer_.work();  // one unit of the next instant's step
    }
    Active<S> x, ar;
    x.q << e.position_m.z(), e.euler_rad;
    x.q_dot << e.velocity_mps.z(), e.euler_rate_radps;
    ar.q << r.position_m.z(), prefilter_.value(), r.yaw_rad;
    ar.q_dot << r.velocity_mps.z(), prefilter_.rate(), r.yaw_rate_radps;
    ar.q_ddot << r.acceleration_mps2.z(), prefilter_.acceleration(target_), r.yaw_acceleration_radps2;
    const InnerCommand<S> in = inner_.update(x, ar, inner_dt_, saturated_);
    if (!std::isfinite(in.thrust_n) || !all_finite(in.torque)) {  // ∫e and the prefilter untouched; the MPC undone
      // Only a step this update ran is undone: spread, an update between the instants may have ended the
      // next instant's step, which stays.
      if (out.flags & kOuterUpdated) outer_.restore(undo_.outer);
      target_ = undo_.target;
      if (!prefilter_on_) prefilter_.reset(target_);
      tilt_clamped_ = undo_.clamped, outer_saturated_ = undo_.saturated, last_period_ = undo_.period;
      return rejected();
    }
    prefilter_.step(target_);

    out.generalized << in.thrust_n, in.torque;
    const Mat3<S> w_inv_t = body_rate_to_euler_rate(in.trig).transpose();
    if (authority_.enabled) {
      limit_to_authority(out, in.trig);
      saturated_[0] = (out.flags & kThrustLimited) != 0;
      saturated_[1] = saturated_[2] = false;
      saturated_[3] = (out.flags & kYawLimited) != 0;
    } else {
      out.thrust_n = in.thrust_n;
      out.torque_body_nm = w_inv_t * in.torque;
    }
    out.euler_ref_rad << ar.q[1], ar.q[2], ar.q[3];
    out.euler_ref_unfiltered_rad = target_;
    if (tilt_clamped_) out.flags |= kTiltClamped;
    const S half_pi = S(1.57079632679489661923);
    if (std::abs(e.euler_rad.x()) >= half_pi) out.flags |= kLawFailurePhi;
    else if (std::abs(e.euler_rad.y()) >= half_pi) out.flags |= kLawFailureTheta;
    if (!std::isfinite(out.thrust_n) || !all_finite(out.torque_body_nm) || !std::isfinite(out.generalized[0]) ||
        !all_finite(Vec3<S>(out.generalized.template tail<3>())))
      return rejected();
    held_ = out;
    return out;
  }

  /// What the allocator did with the last command (rotors mode): its channels integrate conditionally.
  void allocation_result(bool thrust_limited, bool roll_pitch_limited, bool yaw_limited) {
    if (!authority_.enabled) return;  // the paper's wrench mode: the paper's law, no anti-windup
    saturated_[0] |= thrust_limited;
    saturated_[1] |= roll_pitch_limited;
    saturated_[2] |= roll_pitch_limited;
    saturated_[3] |= yaw_limited;
    outer_saturated_ |= roll_pitch_limited;
  }

  const InnerLaw<S>& inner() const { return inner_; }
  const MixerGains<S>& mixer() const { return mixer_; }
  const XyMpc<S, N2, NU>& outer() const { return outer_; }
  int64_t inner_period_us() const { return inner_period_us_; }
  S feedforward_lead_s() const { return lead_s_; }
  int64_t outer_period_us() const { return outer_period_us_; }

 private:
  /// The MPC's instant: its step (immediate) or the step solved before it applied and the next started
  /// (spread); false: its result is not finite, nothing committed. Out of update's frame (QT_CORE_NOINLINE)
  /// so that its stack and the inner law's are not added.
  QT_CORE_NOINLINE bool outer_instant(const Estimate<S>& e, const Reference<S, N2>& r, int64_t t_us, uint32_t& flags) {
    const S cos_yaw = std::cos(e.euler_rad.z()), sin_yaw = std::sin(e.euler_rad.z());
    const S m = inner_.gains().mass_kg, g = inner_.gains().gravity_mps2;
    S thrust[N2];
    thrust[0] = m * (g + r.acceleration_mps2.z());
    for (int j = 1; j < N2; ++j) thrust[j] = m * (g + r.preview_acceleration_mps2[j].z());
    Vec2<S> u_d[NU];  // the virtual vehicle's (u_xd, u_yd) at t + jΔt (eq. 35)
    if (lead_s_ > S(0)) {  // each move's direction from the acceleration lead_s later, at its own thrust (eq. 35 there)
      for (int j = 0; j < NU; ++j) {
        const Vec3<S>& a = r.lead_acceleration_mps2[j];
        u_d[j] = (m / (m * (g + a.z()))) * a.template head<2>();
      }
    } else {
      u_d[0] = (m / thrust[0]) * r.acceleration_mps2.template head<2>();
      for (int j = 1; j < NU; ++j) u_d[j] = (m / thrust[j]) * r.preview_acceleration_mps2[j].template head<2>();
    }
    Eigen::Matrix<S, 4, 1> err;
    err << e.position_m.x() - r.position_m.x(), e.velocity_mps.x() - r.velocity_mps.x(),
        e.position_m.y() - r.position_m.y(), e.velocity_mps.y() - r.velocity_mps.y();
    const bool saturated = authority_.enabled && (outer_saturated_ || tilt_clamped_);
    const Vec2<S> u_now = outer_.needs_present_direction() ? thrust_direction_xy<S>(e.euler_rad) : Vec2<S>::Zero();
    OuterResult<S> o;
    if (!outer_.spread()) {
      o = outer_.update(err, thrust, u_d, cos_yaw, sin_yaw, saturated, u_now);
    } else {
      // The next instant's step: U1d and u_d at k + 1 + j, from the preview's entry j + 1 (the lead's
      // entry j + 1); an entry beyond what the caller gives (N2 − 1, the lead's NU − 1) is held at the last.
      S next_thrust[N2];
      Vec2<S> next_u_d[NU];
      for (int j = 0; j < N2; ++j) next_thrust[j] = m * (g + r.preview_acceleration_mps2[j + 1 < N2 ? j + 1 : N2 - 1].z());
      for (int j = 0; j < NU; ++j) {
        const Vec3<S>& a = lead_s_ > S(0) ? r.lead_acceleration_mps2[j + 1 < NU ? j + 1 : NU - 1]
                                          : r.preview_acceleration_mps2[j + 1 < N2 ? j + 1 : N2 - 1];
        next_u_d[j] = (m / (m * (g + a.z()))) * a.template head<2>();
      }
      o = outer_.begin_spread(err, thrust[0], u_d[0], next_thrust, next_u_d, cos_yaw, sin_yaw, saturated, u_now);
      if (o.late) flags |= kOuterLate;
    }
    if (!o.valid) return false;
    target_ << o.attitude.roll_rad, o.attitude.pitch_rad;
    if (!prefilter_on_) prefilter_.reset(target_);
    tilt_clamped_ = o.attitude.clamped;
    outer_saturated_ = false;
    last_period_ = period(t_us);
    flags |= kOuterUpdated;
    return true;
  }
  static constexpr int64_t kNone = INT64_MIN;
  int64_t period(int64_t t_us) const { return period_index(t_us, outer_period_us_); }
  static bool finite(const Estimate<S>& e) {
    return all_finite(e.position_m) && all_finite(e.velocity_mps) && all_finite(e.euler_rad) && all_finite(e.euler_rate_radps);
  }
  bool finite(const Reference<S, N2>& r) const {
    if (!all_finite(r.position_m) || !all_finite(r.velocity_mps) || !all_finite(r.acceleration_mps2) ||
        !std::isfinite(r.yaw_rad) || !std::isfinite(r.yaw_rate_radps) || !std::isfinite(r.yaw_acceleration_radps2))
      return false;
    for (int j = 1; j < N2; ++j)
      if (!all_finite(r.preview_acceleration_mps2[j])) return false;
    if (lead_s_ > S(0))
      for (int j = 0; j < NU; ++j)
        if (!all_finite(r.lead_acceleration_mps2[j])) return false;
    return true;
  }
  Command<S> rejected() const {
    Command<S> c = held_;
    c.flags = (c.flags & ~uint32_t(kOuterUpdated)) | kInputRejected;
    return c;
  }
  /// U1 clamped to the collective range; the yaw acceleration demand cut so that τ_B,z fits the yaw
  /// authority at that thrust (control/controller.hpp, limit_to_rotor_authority).
  void limit_to_authority(Command<S>& out, const Trig<S>& t) const {
    const Authority<S>& a = authority_;
    const S u1 = out.generalized[0] < a.thrust_min_n() ? a.thrust_min_n()
                 : out.generalized[0] > a.thrust_max_n() ? a.thrust_max_n() : out.generalized[0];
    if (u1 != out.generalized[0]) out.flags |= kThrustLimited;
    out.generalized[0] = u1;
    const Mat3<S> w = euler_rate_to_body_rate(t);
    const Vec3<S> per_yaw_acc = inner_.gains().inertia_kgm2.cwiseProduct(w.col(2));
    Vec3<S> tau_b = body_rate_to_euler_rate(t).transpose() * out.generalized.template tail<3>();
    const S limit = a.yaw_torque_max_nm(u1);
    if (std::abs(tau_b.z()) > limit && std::abs(per_yaw_acc.z()) > S(1e-9)) {
      const S clamped = tau_b.z() < -limit ? -limit : limit;
      const S delta = (clamped - tau_b.z()) / per_yaw_acc.z();
      tau_b += delta * per_yaw_acc;
      out.generalized.template tail<3>() += delta * (w.transpose() * per_yaw_acc);
      out.flags |= kYawLimited;
    }
    out.thrust_n = u1;
    out.torque_body_nm = tau_b;
  }

  Authority<S> authority_;
  MixerGains<S> mixer_;
  bool prefilter_on_ = true;
  int64_t inner_period_us_ = 1000, outer_period_us_ = 100000;
  InnerLaw<S> inner_;
  XyMpc<S, N2, NU> outer_;
  Prefilter<S> prefilter_;
  S inner_dt_ = S(1e-3);
  S lead_s_ = S(0);
  int64_t last_period_ = kNone;
  Vec2<S> target_ = Vec2<S>::Zero();
  bool tilt_clamped_ = false, outer_saturated_ = false;
  bool saturated_[4] = {false, false, false, false};
  Command<S> held_;
  struct Undo {
    typename XyMpc<S, N2, NU>::State outer;
    Vec2<S> target = Vec2<S>::Zero();
    bool clamped = false, saturated = false;
    int64_t period = kNone;
  } undo_;
};

}  // namespace qt_core
