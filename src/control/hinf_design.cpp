#include "control/hinf_design.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <unsupported/Eigen/MatrixFunctions>

#include "model/lagrangian.hpp"

namespace quadtrack {

namespace {

const char* const kChannel[4] = {"z", "phi", "theta", "psi"};

struct HoverGains {
  double kd, kp, ki;
};

// Channel i's hover gains from its eq. 28 weights (the closed form of hinf_gains.hpp with C_aa = 0).
HoverGains hover_gains(const HinfWeights& w, double inertia) {
  const double sigma = std::sqrt(w.omega2 * w.omega2 + 2.0 * w.omega1 * w.omega3);
  const double b = 1.0 / (inertia * w.omega_u * w.omega_u);
  return {sigma / w.omega1 + b, w.omega3 / w.omega1 + sigma * b / w.omega1, w.omega3 * b / w.omega1};
}

std::array<std::complex<double>, 3> poles(const HoverGains& g) { return hover_loop_poles(g.kd, g.kp, g.ki); }

}  // namespace

std::array<std::complex<double>, 3> hover_loop_poles(double k_d, double k_p, double k_i) {
  Eigen::Matrix3d c;  // companion matrix of s³ + k_d s² + k_p s + k_i
  c << -k_d, -k_p, -k_i, 1, 0, 0, 0, 1, 0;
  const Eigen::Vector3cd ev = c.eigenvalues();
  std::array<std::complex<double>, 3> p{ev[0], ev[1], ev[2]};
  std::sort(p.begin(), p.end(), [](auto a, auto b) { return a.real() < b.real(); });
  return p;
}

void WeightDesignOptions::validate() const {
  std::ostringstream os;
  for (int i = 0; i < 4; ++i)
    if (!std::isfinite(envelope[i]) || envelope[i] <= 0) {
      os << "envelope " << kChannel[i] << " = " << envelope[i] << ": expected a finite error > 0";
      throw std::invalid_argument(os.str());
    }
  if (!std::isfinite(authority_fraction) || authority_fraction <= 0 || authority_fraction > 1)
    os << "authority fraction = " << authority_fraction << ": expected a number in (0, 1]";
  else if (!std::isfinite(lag_fraction) || lag_fraction <= 0)
    os << "lag fraction = " << lag_fraction << ": expected a finite number > 0";
  else if (!std::isfinite(rate_fraction) || rate_fraction <= 0)
    os << "rate fraction = " << rate_fraction << ": expected a finite number > 0";
  else if (!std::isfinite(motor_time_constant_s) || motor_time_constant_s < 0)
    os << "motor time constant = " << motor_time_constant_s << ": expected a finite time >= 0 [s]";
  else if (!std::isfinite(inner_rate_hz) || inner_rate_hz <= 0)
    os << "inner rate = " << inner_rate_hz << ": expected a finite rate > 0 [Hz]";
  else
    return;
  throw std::invalid_argument(os.str());
}

Vector4d hover_authority(const VehicleParams& nominal, const ActuatorParams& actuator) {
  const double hover = nominal.mass_kg * nominal.gravity_mps2;
  Vector4d a;
  if (actuator.mode == ActuatorMode::wrench) {
    a << std::min(actuator.thrust_max_n - hover, hover - actuator.thrust_min_n), actuator.torque_max_nm;
    return a;
  }
  // Rotors: from hover thrusts f_h = m g / 4, the command δ·e_i moves the rotors by δ·A⁻¹e_i; the largest
  // δ keeps every rotor within [f_min, f_max] (the symmetric limit: the smaller of +δ and −δ).
  const Actuator act(actuator, nominal.arm_length_m);
  const Eigen::Matrix4d inv = act.allocation().inverse();
  const double fh = hover / 4.0;
  for (int i = 0; i < 4; ++i) {
    double d = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 4; ++k) {
      const double g = std::abs(inv(k, i));
      if (g < 1e-15) continue;
      d = std::min(d, std::min(actuator.rotor_thrust_max_n - fh, fh - actuator.rotor_thrust_min_n) / g);
    }
    a[i] = d;
  }
  return a;
}

double step_demand_peak(double inertia, double k_d, double k_p, double k_i, double e0) {
  Eigen::Matrix3d A;  // state [ė, e, ∫e]
  A << -k_d, -k_p, -k_i, 1, 0, 0, 0, 1, 0;
  const Eigen::Vector3cd ev = A.eigenvalues();
  double fast = 0, slow = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (!(ev[i].real() < 0)) throw std::invalid_argument("step_demand_peak: the hover loop is not stable");
    fast = std::max(fast, std::abs(ev[i]));
    slow = std::min(slow, -ev[i].real());
  }
  const Eigen::Vector3d x0(0.0, e0, 0.0);
  const Eigen::RowVector3d c(-k_d, -k_p, -k_i);  // ë = c·x
  double peak = std::abs(c.dot(x0));
  // Geometric grid from 1e-3 of the fastest time constant to 10 slowest: the demand is a sum of three
  // exponentials, smooth on this scale; 400 points per run resolve its extrema to well under 1 %.
  const double t0 = 1e-3 / fast, t1 = 10.0 / slow;
  const int n = 400;
  const double ratio = std::pow(t1 / t0, 1.0 / (n - 1));
  double t = t0;
  for (int k = 0; k < n; ++k, t *= ratio) {
    const Eigen::Matrix3d phi = (A * t).exp();
    peak = std::max(peak, std::abs(c.dot(phi * x0)));
  }
  return inertia * peak;
}

WeightDesign design_hinf_weights(const VehicleParams& nominal, const Vector4d& authority, const HinfChannelWeights& input,
                                 const WeightDesignOptions& o) {
  o.validate();
  input.validate();
  const PartitionedModel pm = partitioned_model(VehicleState{}, nominal);  // hover: I_aa diagonal, C_aa = 0
  WeightDesign out;
  out.input = input;
  out.design = input;
  double pole_limit = o.rate_fraction * o.inner_rate_hz;
  if (o.motor_time_constant_s > 0) pole_limit = std::min(pole_limit, o.lag_fraction / o.motor_time_constant_s);
  double omega_u_max = 0, gamma_ratio = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 4; ++i) {
    const HinfWeights w = input.channel(i);
    if (!(w.omega3 > 0))
      throw std::invalid_argument(std::string("channel ") + kChannel[i] +
                                  ": omega3 = 0; the design keeps integral action (the Theorem's conditions need omega3 > 0)");
    if (!(authority[i] > 0) || !std::isfinite(authority[i])) {
      std::ostringstream os;
      os << "channel " << kChannel[i] << ": the actuator has no authority at hover (" << authority[i]
         << "); the vehicle cannot hover with these limits";
      throw std::invalid_argument(os.str());
    }
    ChannelWeightDesign& d = out.channels[static_cast<std::size_t>(i)];
    d.inertia = pm.I_aa(i, i);
    d.envelope = o.envelope[i];
    d.authority = authority[i];
    d.pole_limit = pole_limit;
    const HoverGains g_in = hover_gains(w, d.inertia);
    d.demand_input = step_demand_peak(d.inertia, g_in.kd, g_in.kp, g_in.ki, d.envelope);
    d.poles_input = poles(g_in);
    // The shape poles: roots of s² + (σ/ω1) s + ω3/ω1.
    const double sigma = std::sqrt(w.omega2 * w.omega2 + 2.0 * w.omega1 * w.omega3);
    const double sum = sigma / w.omega1, product = w.omega3 / w.omega1;
    const double disc = sum * sum - 4.0 * product;
    const double p_fast = disc >= 0 ? 0.5 * (sum + std::sqrt(disc)) : std::sqrt(product);
    const double budget = o.authority_fraction * d.authority;
    // A limit within rounding of 1 keeps the shape as given: a shape this design scaled onto a limit
    // evaluates it to 1 ± a few ulp, so designing the design's output again changes no weight.
    const auto kept = [](double scale) { return scale >= 1.0 - 1e-12 ? 1.0 : scale; };
    d.lambda = std::min({1.0, kept(pole_limit / p_fast), kept(std::sqrt(budget / (2.0 * d.inertia * product * d.envelope)))});
    HinfWeights v = w;
    v.omega2 = d.lambda * w.omega2;
    v.omega3 = d.lambda * d.lambda * w.omega3;
    auto demand = [&](double b) {
      v.omega_u = 1.0 / std::sqrt(d.inertia * b);
      const HoverGains g = hover_gains(v, d.inertia);
      try {
        return step_demand_peak(d.inertia, g.kd, g.kp, g.ki, d.envelope);
      } catch (const std::invalid_argument&) {
        std::ostringstream os;
        os << "channel " << kChannel[i] << ": with the envelope " << d.envelope << " (--envelope) the designed hover "
           << "loop is not stable (its weights scale to omega2 = " << v.omega2 << ", omega3 = " << v.omega3
           << "); give a smaller envelope";
        throw std::invalid_argument(os.str());
      }
    };
    if (demand(pole_limit) <= budget) {
      d.b = pole_limit;
      d.limited_by = "pole limit";
    } else {
      // demand(b) → I·λ²·p1p2·e ≤ budget/2 as b → 0, and is increasing in b: bisect in log b.
      double lo = pole_limit * 1e-9, hi = pole_limit;
      for (int it = 0; it < 100 && hi / lo > 1.0 + 1e-10; ++it) {
        const double mid = std::sqrt(lo * hi);
        (demand(mid) <= budget ? lo : hi) = mid;
      }
      d.b = lo;
      d.limited_by = "authority";
    }
    v.omega_u = 1.0 / std::sqrt(d.inertia * d.b);
    const HoverGains g_out = hover_gains(v, d.inertia);
    d.demand_design = step_demand_peak(d.inertia, g_out.kd, g_out.kp, g_out.ki, d.envelope);
    d.poles_design = poles(g_out);
    out.design.omega2[i] = v.omega2;
    out.design.omega3[i] = v.omega3;
    out.design.omega_u[i] = v.omega_u;
    omega_u_max = std::max(omega_u_max, v.omega_u);
    gamma_ratio = std::min(gamma_ratio, input.gamma / input.omega_u[i]);
  }
  out.design.gamma = gamma_ratio * omega_u_max;
  synthesize_hinf(channel_general_weights(out.design));  // the Theorem's conditions; throws HinfInfeasible
  return out;
}

}  // namespace quadtrack
