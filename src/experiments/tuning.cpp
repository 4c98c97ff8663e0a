#include "experiments/tuning.hpp"

#include <cmath>
#include <stdexcept>

namespace quadtrack {

BaselineTuning tune_baseline_z(const Scenario& proposed, const Scenario& baseline, double tolerance, double R_min,
                               double R_max, int threads) {
  if (proposed.controller != "underactuated_hinf" ||
      baseline.controller != "fully_actuated_hinf_mpcxyz")
    throw std::invalid_argument("tune-baseline: expected a proposed (underactuated_hinf) and a baseline "
                                "(fully_actuated_hinf_mpcxyz) scenario, in that order");
  if (!(tolerance > 0) || !(R_min > 0) || !(R_max > R_min))
    throw std::invalid_argument("tune-baseline: need tolerance > 0 and 0 < R_min < R_max");
  BaselineTuning t;
  t.tolerance = tolerance;
  t.R_min = R_min;
  t.R_max = R_max;
  t.Q_z_diag = baseline.outer_z.Q_diag;
  t.target_ise_z = run_scenario(nominal_plant(proposed), Record::none).metrics.ise[2];

  const Scenario base = nominal_plant(baseline);
  auto with_r = [&](double r) {
    Scenario s = base;
    s.outer_z.R = r;
    return s;
  };
  std::vector<Scenario> grid;
  const int per_decade = 4;
  const int n = static_cast<int>(std::round(per_decade * std::log10(R_max / R_min)));
  for (int k = 0; k <= n; ++k) grid.push_back(with_r(R_min * std::pow(10.0, static_cast<double>(k) / per_decade)));
  const std::vector<RunOutput> runs = run_scenarios(grid, threads, Record::none);
  for (std::size_t k = 0; k < runs.size(); ++k)
    t.evaluated.push_back({grid[k].outer_z.R, runs[k].metrics.ise[2], runs[k].sim.status.code});

  auto miss = [&](const TuningPoint& p) {
    return p.status == ExitCode::ok ? std::abs(p.ise_z / t.target_ise_z - 1.0) : 1e300;
  };
  TuningPoint best = t.evaluated.front();
  for (const TuningPoint& p : t.evaluated)
    if (miss(p) < miss(best)) best = p;
  // First bracket where the ISE crosses the target.
  for (std::size_t k = 0; k + 1 < t.evaluated.size() && miss(best) > tolerance; ++k) {
    TuningPoint lo = t.evaluated[k], hi = t.evaluated[k + 1];
    if (lo.status != ExitCode::ok || hi.status != ExitCode::ok) continue;
    if ((lo.ise_z - t.target_ise_z) * (hi.ise_z - t.target_ise_z) > 0) continue;
    for (int it = 0; it < 40 && miss(best) > tolerance; ++it) {
      const double mid_r = std::sqrt(lo.R_z * hi.R_z);
      const RunOutput r = run_scenario(with_r(mid_r), Record::none);
      const TuningPoint mid{mid_r, r.metrics.ise[2], r.sim.status.code};
      t.evaluated.push_back(mid);
      if (miss(mid) < miss(best)) best = mid;
      if ((lo.ise_z - t.target_ise_z) * (mid.ise_z - t.target_ise_z) <= 0) hi = mid; else lo = mid;
    }
    break;
  }
  t.chosen_R_z = best.R_z;
  t.achieved_ise_z = best.ise_z;
  t.matched = miss(best) <= tolerance;
  t.floor_ise_z = 1e300;
  for (const TuningPoint& p : t.evaluated)
    if (p.status == ExitCode::ok) t.floor_ise_z = std::min(t.floor_ise_z, p.ise_z);
  return t;
}

}  // namespace quadtrack
