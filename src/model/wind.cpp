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

DrydenFilter::DrydenFilter(const DrydenScales& s, double V, int c, double dt, unsigned long seed)
    : gen_(seed), component_(c) {
  // White noise of one-sided PSD 1 (rad/s) has intensity q = π: samples √(π/dt)·N(0, 1).
  amplitude_ = std::sqrt(kPi / dt);
  if (c == 0) {
    const double T = s.L_u_m / V;
    gain_ = s.sigma_u_mps * std::sqrt(2 * s.L_u_m / (kPi * V));
    a_ = std::exp(-dt / T);
    return;
  }
  const double L = c == 1 ? s.L_v_m : s.L_w_m, sg = c == 1 ? s.sigma_v_mps : s.sigma_w_mps;
  const double T = L / V;
  gain_ = sg * std::sqrt(L / (kPi * V));
  a_ = std::exp(-dt / T);
  dt_over_T_ = dt / T;
}

double DrydenFilter::next() {
  if (component_ == 0) {
    // y' = (gain·η − y)/T, exact for a held input: y ← e^{−dt/T} y + (1 − e^{−dt/T}) gain η.
    x1_ = a_ * x1_ + (1 - a_) * gain_ * amplitude_ * noise_(gen_);
    return x1_;
  }
  // (1 + √3 T s)/(1 + T s)² as two first-order lags x1' = (η − x1)/T, x2' = (x1 − x2)/T, output
  // y = gain·(x2 + √3 T x2') = gain·(x2 + √3 (x1 − x2)), each stage discretised exactly for a held input.
  const double eta = amplitude_ * noise_(gen_);
  const double x1_new = a_ * x1_ + (1 - a_) * eta;
  // second stage with the first stage's input held: exact response of the cascade to a held η
  const double x2_new = a_ * x2_ + (1 - a_) * eta - dt_over_T_ * a_ * (eta - x1_);
  x1_ = x1_new;
  x2_ = x2_new;
  return gain_ * (x2_ + std::sqrt(3.0) * (x1_ - x2_));
}

std::vector<double> dryden_component(const DrydenScales& s, double V, int c, double dt, std::size_t n, unsigned long seed) {
  DrydenFilter f(s, V, c, dt, seed);
  std::vector<double> out(n);
  for (double& y : out) y = f.next();
  return out;
}

WindSeries::WindSeries(const std::vector<Disturbance>& ds, double dt, double duration, const Eigen::Vector3d& steady)
    : steady_(steady), dt_(dt) {
  for (const Disturbance& d : ds)
    if (d.type == DisturbanceType::dryden) dryden_.push_back(d);
  if (dryden_.empty()) return;
  n_ = static_cast<std::size_t>(std::ceil(duration / dt)) + 2;
  restart();
}

void WindSeries::restart() {
  sources_.clear();
  for (const Disturbance& d : dryden_) {
    Source src;
    const DrydenScales sc = dryden_scales(d.altitude_m, d.wind_speed_20ft_mps);
    for (int c = 0; c < 3; ++c) src.filters[static_cast<std::size_t>(c)] = DrydenFilter(sc, d.airspeed_mps, c, dt_, d.seed * 3 + c);
    src.t_s = d.t_s;
    src.duration_s = d.duration_s;
    sources_.push_back(std::move(src));
  }
  next_ = 0;
  k_ = 0;
  for (Eigen::Vector3d& w : window_) w = next_ < n_ ? generate() : Eigen::Vector3d::Zero();
}

Eigen::Vector3d WindSeries::generate() {
  // Every filter advances every step (its noise is drawn whether or not its gust is on), so a sample
  // depends only on its index: the same as drawing each component's series in full, then masking it.
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  const double t = static_cast<double>(next_) * dt_;
  for (Source& src : sources_) {
    const bool on = !(t < src.t_s || (src.duration_s > 0 && t > src.t_s + src.duration_s));
    for (int c = 0; c < 3; ++c) {
      const double v = src.filters[static_cast<std::size_t>(c)].next();
      if (on) w[c] += v;
    }
  }
  ++next_;
  return w;
}

Eigen::Vector3d WindSeries::gust_at(double t) {
  if (sources_.empty() || t < 0) return Eigen::Vector3d::Zero();
  const double s = t / dt_;
  const std::size_t k = std::min(static_cast<std::size_t>(s), n_ - 1);
  if (k < k_) restart();  // asked for the past (a reset): replay from the start, the same samples again
  while (k + 1 > k_ + 2 && k_ + 3 < n_ + 1) {  // slide the window until it holds samples k and k + 1
    window_[0] = window_[1];
    window_[1] = window_[2];
    ++k_;
    if (next_ < n_) window_[2] = generate();
  }
  const std::size_t i = k - k_;
  if (k + 1 >= n_) return window_[i];  // the series' last sample, n − 1
  const double f = s - static_cast<double>(k);
  return (1 - f) * window_[i] + f * window_[i + 1];
}

}  // namespace quadtrack
