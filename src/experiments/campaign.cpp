#include "experiments/campaign.hpp"

#include <optional>

#include "sim/interrupt.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

namespace quadtrack {

std::string to_string(Sampling s) {
  switch (s) {
    case Sampling::vertices: return "vertices";
    case Sampling::lhs: return "lhs";
    case Sampling::monte_carlo: return "monte_carlo";
  }
  return "?";
}

std::size_t sample_count(const UncertaintySet& u) {
  if (u.sampling != Sampling::vertices) return static_cast<std::size_t>(std::max(u.samples, 0));
  if (u.names.size() > 20) throw std::invalid_argument("uncertainty: vertices of more than 20 parameters (2^P runs)");
  return std::size_t{1} << u.names.size();
}

std::vector<UncertaintySample> draw_samples(const UncertaintySet& u) {
  const std::size_t P = u.names.size();
  std::vector<UncertaintySample> out;
  if (u.sampling == Sampling::vertices) {
    sample_count(u);  // refuses more than 20 parameters
    for (std::size_t k = 0; k < (std::size_t{1} << P); ++k) {
      UncertaintySample s{static_cast<int>(k), {}};
      for (std::size_t p = 0; p < P; ++p) s.factors.push_back((k >> p) & 1 ? u.ranges[p].second : u.ranges[p].first);
      out.push_back(s);
    }
    return out;
  }
  std::mt19937_64 gen(u.seed);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int n = u.samples;
  std::vector<std::vector<double>> unit(P, std::vector<double>(n));
  for (std::size_t p = 0; p < P; ++p) {
    if (u.sampling == Sampling::lhs) {
      std::vector<int> strata(n);
      for (int i = 0; i < n; ++i) strata[i] = i;
      for (int i = n - 1; i > 0; --i) std::swap(strata[i], strata[std::uniform_int_distribution<int>(0, i)(gen)]);
      for (int i = 0; i < n; ++i) unit[p][i] = (strata[i] + U(gen)) / n;
    } else {
      for (int i = 0; i < n; ++i) unit[p][i] = U(gen);
    }
  }
  for (int i = 0; i < n; ++i) {
    UncertaintySample s{i, {}};
    for (std::size_t p = 0; p < P; ++p)
      s.factors.push_back(u.ranges[p].first + unit[p][i] * (u.ranges[p].second - u.ranges[p].first));
    out.push_back(s);
  }
  return out;
}

Scenario apply_sample(const Scenario& base, const UncertaintySet& u, const UncertaintySample& sample) {
  Scenario s = base;
  // Each sample flies its own turbulence and sensor-noise realisation (seeds offset by the sample index).
  for (Disturbance& d : s.disturbances)
    if (d.type == DisturbanceType::dryden) d.seed += 7919ul * static_cast<unsigned long>(sample.index);
  s.sensors.seed += 104729ul * static_cast<unsigned long>(sample.index);
  for (std::size_t p = 0; p < u.names.size(); ++p) {
    const std::string& n = u.names[p];
    const double f = sample.factors[p];
    if (n == "mass") s.plant.mass_scale *= f;
    else if (n == "Ixx") s.plant.inertia_scale.x() *= f;
    else if (n == "Iyy") s.plant.inertia_scale.y() *= f;
    else if (n == "Izz") s.plant.inertia_scale.z() *= f;
    else if (n == "cross_inertia") s.plant.cross_inertia_kgm2 *= f;
    else if (n == "motor_time_constant") s.plant.actuator.motor_time_constant_s *= f;
    else if (n == "drag_to_thrust") s.plant.actuator.drag_to_thrust_m *= f;
    else throw std::invalid_argument("unknown uncertain parameter " + n);
  }
  return s;
}

namespace {

// Regularised incomplete beta I_x(a, b) by its continued fraction (modified Lentz), using the symmetry
// I_x(a, b) = 1 − I_{1−x}(b, a) where the fraction converges slowly.
double incomplete_beta(double x, double a, double b) {
  if (x <= 0) return 0.0;
  if (x >= 1) return 1.0;
  if (x > (a + 1) / (a + b + 2)) return 1.0 - incomplete_beta(1 - x, b, a);
  const double front = std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x)) / a;
  const double tiny = 1e-300;
  double f = 1.0, c = 1.0, d = 0.0;
  for (int i = 0; i <= 400; ++i) {
    const int m = i / 2;
    double num;
    if (i == 0) num = 1.0;
    else if (i % 2 == 0) num = m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m));
    else num = -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1));
    d = 1.0 + num * d;
    d = std::abs(d) < tiny ? tiny : d;
    d = 1.0 / d;
    c = 1.0 + num / c;
    c = std::abs(c) < tiny ? tiny : c;
    const double cd = c * d;
    f *= cd;
    if (std::abs(1.0 - cd) < 1e-15) break;
  }
  return front * (f - 1.0);
}

double beta_quantile(double p, double a, double b) {
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 200; ++it) {
    const double mid = 0.5 * (lo + hi);
    (incomplete_beta(mid, a, b) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

std::pair<double, double> clopper_pearson_95(int k, int n) {
  if (n <= 0) return {0.0, 1.0};
  const double alpha = 0.05;
  const double lo = k == 0 ? 0.0 : beta_quantile(alpha / 2, k, n - k + 1);
  const double hi = k == n ? 1.0 : beta_quantile(1 - alpha / 2, k + 1, n - k);
  return {lo, hi};
}

double cvar95(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end(), std::greater<double>());
  const std::size_t tail = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(0.05 * v.size())));
  double s = 0;
  for (std::size_t i = 0; i < tail; ++i) s += v[i];
  return s / tail;
}

SweepSummary summarise(const std::vector<SweepRow>& rows) {
  SweepSummary s;
  s.runs = static_cast<int>(rows.size());
  for (const SweepRow& r : rows) {
    s.invalid_configs += r.status == ExitCode::invalid_config;
    s.failures += r.status == ExitCode::diverged || r.status == ExitCode::controller_failed;  // flown, not ok
    s.ok_runs += r.status == ExitCode::ok;
    s.settled_runs += r.status == ExitCode::ok && r.settled;
    s.settling_not_observed_runs += r.status == ExitCode::ok && !r.settle_observed;
  }
  std::tie(s.failure_rate_ci_low, s.failure_rate_ci_high) = clopper_pearson_95(s.failures, s.runs - s.invalid_configs);
  for (int i = 0; i < 6; ++i) {
    std::vector<double> v;
    for (const SweepRow& r : rows)
      if (r.status == ExitCode::ok) v.push_back(r.ise[i]);
    if (v.empty()) continue;
    StateSummary& st = s.ise[i];
    double sum = 0;
    for (double x : v) sum += x;
    st.mean = sum / v.size();
    std::vector<double> sorted = v;
    std::sort(sorted.begin(), sorted.end());
    const std::size_t n = sorted.size();
    st.median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    // P95 by linear interpolation between order statistics (type 7).
    const double h = 0.95 * (n - 1);
    const std::size_t lo = static_cast<std::size_t>(std::floor(h));
    st.p95 = sorted[lo] + (h - lo) * (sorted[std::min(lo + 1, n - 1)] - sorted[lo]);
    st.worst = sorted.back();
    st.cvar95 = cvar95(v);
  }
  return s;
}

std::optional<std::string> no_sample_flies(const Scenario& s, const UncertaintySet& u,
                                           const std::vector<UncertaintySample>& samples) {
  std::string first;
  for (const UncertaintySample& x : samples) {
    try {
      apply_sample(s, u, x).plant_params().validate();
      return std::nullopt;
    } catch (const std::invalid_argument& e) {
      if (first.empty()) first = "sample " + std::to_string(x.index) + ": " + e.what();
    }
  }
  if (samples.empty()) return std::nullopt;
  return "none of the " + std::to_string(samples.size()) + " samples gives a plant that can be flown (" + first +
         "); narrow uncertainty.parameters";
}

std::vector<SweepRow> run_sweep(const Scenario& s, const UncertaintySet& u, const std::vector<UncertaintySample>& samples,
                                int threads, int shard_index, int shard_count, const std::atomic<bool>& stop,
                                std::atomic<int>& progress) {
  std::vector<const UncertaintySample*> mine;
  for (const UncertaintySample& x : samples)
    if (x.index % shard_count == shard_index) mine.push_back(&x);
  std::vector<SweepRow> rows(mine.size());
  std::vector<char> done(mine.size(), 0);
  parallel_for(
      mine.size(), threads,
      [&](std::size_t i) {
        if (interrupt_signal().load(std::memory_order_relaxed) != 0) return;  // stopping: start nothing new
        SweepRow& row = rows[i];
        row.index = mine[i]->index;
        row.factors = mine[i]->factors;
        const Scenario sample = apply_sample(s, u, *mine[i]);
        try {
          sample.plant_params().validate();  // the same check the loader makes of a written plant
        } catch (const std::invalid_argument& e) {
          row.status = ExitCode::invalid_config;
          row.reason = std::string("plant: ") + e.what();
        }
        if (row.status != ExitCode::invalid_config) {
          std::optional<RunOutput> flown;
          try {
            flown.emplace(run_scenario(sample, Record::none));
          } catch (const Interrupted&) {
            return;  // a run cut short is not a result: the sweep keeps only the finished ones
          }
          const RunOutput& r = *flown;
          row.status = r.sim.status.code;
          row.reason = r.sim.status.reason;
          row.ise = r.metrics.ise;
          row.iae = r.metrics.iae;
          row.rmse = r.metrics.rmse;
          row.settled = r.settling.settled;
          row.settle_observed = r.settling.observed;
          row.settle_max_error_m = r.settling.max_position_error_m;
        }
        done[i] = 1;
        ++progress;
      },
      &stop);
  std::vector<SweepRow> finished;
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (done[i]) finished.push_back(rows[i]);
  return finished;
}

}  // namespace quadtrack
