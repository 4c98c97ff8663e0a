#include "model/wind.hpp"

#include <cmath>
#include <random>

namespace quadtrack {

namespace {
constexpr double kFt = 0.3048;
constexpr double kPi = 3.141592653589793;
}  // namespace

DrydenScales dryden_scales(double h_m, double w20_mps) {
  const double h = std::max(h_m / kFt, 10.0);  // the low-altitude forms hold above ~10 ft
  const double w20 = w20_mps / kFt;
  const double k = 0.177 + 0.000823 * h;
  DrydenScales s;
  s.L_w_m = h * kFt;
  s.L_u_m = s.L_v_m = h / std::pow(k, 1.2) * kFt;
  s.sigma_w_mps = 0.1 * w20 * kFt;
  s.sigma_u_mps = s.sigma_v_mps = s.sigma_w_mps / std::pow(k, 0.4);
  return s;
}

double dryden_psd(const DrydenScales& s, double V, int c, double w) {
  if (c == 0) {
    const double a = s.L_u_m * w / V;
    return s.sigma_u_mps * s.sigma_u_mps * (2 * s.L_u_m / (kPi * V)) / (1 + a * a);
  }
  const double L = c == 1 ? s.L_v_m : s.L_w_m, sg = c == 1 ? s.sigma_v_mps : s.sigma_w_mps;
  const double a = L * w / V;
  return sg * sg * (L / (kPi * V)) * (1 + 3 * a * a) / ((1 + a * a) * (1 + a * a));
}

std::vector<double> dryden_component(const DrydenScales& s, double V, int c, double dt, std::size_t n, unsigned long seed) {
  std::mt19937_64 gen(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  // White noise of one-sided PSD 1 (rad/s) has intensity q = π: samples √(π/dt)·N(0, 1).
  const double noise = std::sqrt(kPi / dt);
  std::vector<double> out(n);
  if (c == 0) {
    const double T = s.L_u_m / V, gain = s.sigma_u_mps * std::sqrt(2 * s.L_u_m / (kPi * V));
    // y' = (gain·η − y)/T, exact for a held input: y ← e^{−dt/T} y + (1 − e^{−dt/T}) gain η.
    const double a = std::exp(-dt / T);
    double y = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      y = a * y + (1 - a) * gain * noise * N(gen);
      out[k] = y;
    }
    return out;
  }
  const double L = c == 1 ? s.L_v_m : s.L_w_m, sg = c == 1 ? s.sigma_v_mps : s.sigma_w_mps;
  const double T = L / V, gain = sg * std::sqrt(L / (kPi * V));
  // (1 + √3 T s)/(1 + T s)² as two first-order lags x1' = (η − x1)/T, x2' = (x1 − x2)/T, output
  // y = gain·(x2 + √3 T x2') = gain·(x2 + √3 (x1 − x2)), each stage discretised exactly for a held input.
  const double a = std::exp(-dt / T);
  double x1 = 0, x2 = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double eta = noise * N(gen);
    const double x1_new = a * x1 + (1 - a) * eta;
    // second stage with the first stage's input held: exact response of the cascade to a held η
    const double x2_new = a * x2 + (1 - a) * eta - (dt / T) * a * (eta - x1);
    x1 = x1_new;
    x2 = x2_new;
    out[k] = gain * (x2 + std::sqrt(3.0) * (x1 - x2));
  }
  return out;
}

WindSeries::WindSeries(const std::vector<Disturbance>& ds, double dt, double duration) : dt_(dt) {
  bool any = false;
  for (const Disturbance& d : ds) any |= d.type == DisturbanceType::dryden;
  if (!any) return;
  const std::size_t n = static_cast<std::size_t>(std::ceil(duration / dt)) + 2;
  samples_.assign(n, Eigen::Vector3d::Zero());
  for (const Disturbance& d : ds) {
    if (d.type != DisturbanceType::dryden) continue;
    const DrydenScales sc = dryden_scales(d.altitude_m, d.wind_speed_20ft_mps);
    for (int c = 0; c < 3; ++c) {
      const std::vector<double> v = dryden_component(sc, d.airspeed_mps, c, dt, n, d.seed * 3 + c);
      for (std::size_t k = 0; k < n; ++k) {
        const double t = k * dt;
        if (t < d.t_s || (d.duration_s > 0 && t > d.t_s + d.duration_s)) continue;
        samples_[k][c] += v[k];
      }
    }
  }
}

Eigen::Vector3d WindSeries::at(double t) const {
  if (samples_.empty() || t < 0) return Eigen::Vector3d::Zero();
  const double s = t / dt_;
  const std::size_t k = static_cast<std::size_t>(s);
  if (k + 1 >= samples_.size()) return samples_.back();
  const double f = s - static_cast<double>(k);
  return (1 - f) * samples_[k] + f * samples_[k + 1];
}

}  // namespace quadtrack
