#include "io/compare.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace quadtrack {

Scenario with_controller(Scenario s, ControllerType type, double bw) {
  s.controller = type;
  if (bw > 0 && type == ControllerType::cascade_pid) s.cascade.bandwidth_radps = bw;
  if (bw > 0 && type == ControllerType::geometric_se3) {
    s.se3.attitude_bandwidth_radps = bw;
    s.se3.position_bandwidth_radps = bw / 12.0;
  }
  return s;
}

BandwidthTuning tune_bandwidth(const Scenario& tuning, ControllerType type, int threads) {
  BandwidthTuning t;
  t.controller = type;
  Scenario base = nominal_plant(tuning);
  base.disturbances.clear();
  auto pos_ise = [](const RunOutput& r) {
    return r.sim.status.code == ExitCode::ok ? r.metrics.ise[0] + r.metrics.ise[1] + r.metrics.ise[2] : 1e300;
  };
  t.target_position_ise = pos_ise(run_scenario(with_controller(base, ControllerType::underactuated_hinf), false));
  std::vector<Scenario> grid;
  for (int k = 0; k < 25; ++k) grid.push_back(with_controller(base, type, 10.0 * std::pow(40.0, k / 24.0)));
  const std::vector<RunOutput> runs = run_scenarios(grid, threads, false);
  double best = 1e300;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const double bw = type == ControllerType::cascade_pid ? grid[k].cascade.bandwidth_radps : grid[k].se3.attitude_bandwidth_radps;
    const double ise = pos_ise(runs[k]);
    t.grid.emplace_back(bw, ise);
    const double miss = std::abs(std::log(ise / t.target_position_ise));
    if (miss < best) {
      best = miss;
      t.chosen_radps = bw;
      t.achieved_position_ise = ise;
    }
  }
  return t;
}

std::string compare_csv(const std::vector<ComparisonRow>& rows) {
  std::ostringstream os;
  os << "scenario,controller,status,status_reason";
  for (const char* n : kStateNames) os << ",ise_" << n;
  for (const char* n : kStateNames) os << ",rmse_" << n;
  os << "\n";
  os.precision(9);
  for (const ComparisonRow& r : rows) {
    os << r.scenario << "," << to_string(r.controller) << "," << to_string(r.run->sim.status.code) << ",\""
       << r.run->sim.status.reason << "\"";
    for (double v : r.run->metrics.ise) os << "," << v;
    for (double v : r.run->metrics.rmse) os << "," << v;
    os << "\n";
  }
  return os.str();
}

std::string compare_markdown(const std::vector<ComparisonRow>& rows, const std::vector<BandwidthTuning>& tunings,
                             const std::string& figures) {
  std::ostringstream os;
  char buf[64];
  auto f = [&](double v) {
    std::snprintf(buf, sizeof buf, "%.4g", v);
    return std::string(buf);
  };
  if (!tunings.empty()) {
    os << "### Tuning (nominal circle, no disturbances: match the paper controller's position ISE)\n\n"
          "| controller | target position ISE | chosen bandwidth [rad/s] | its position ISE |\n|---|---:|---:|---:|\n";
    for (const BandwidthTuning& t : tunings)
      os << "| " << to_string(t.controller) << " | " << f(t.target_position_ise) << " | " << f(t.chosen_radps) << " | "
         << f(t.achieved_position_ise) << " |\n";
    os << "\n";
  }
  std::vector<std::string> scenarios;
  for (const ComparisonRow& r : rows)
    if (std::find(scenarios.begin(), scenarios.end(), r.scenario) == scenarios.end()) scenarios.push_back(r.scenario);
  std::map<std::string, std::map<std::string, int>> wins;  // scenario → controller → states won
  for (const std::string& sc : scenarios) {
    std::vector<const ComparisonRow*> rs;
    for (const ComparisonRow& r : rows)
      if (r.scenario == sc) rs.push_back(&r);
    os << "### " << sc << "\n\n| controller | status |";
    for (const char* n : kStateNames) os << " ISE " << n << " |";
    os << " RMSE x | RMSE y | RMSE z |\n|---|---|";
    for (int i = 0; i < 9; ++i) os << "---:|";
    os << "\n";
    std::array<double, 6> best_ise;
    best_ise.fill(1e300);
    std::array<double, 3> best_rmse{1e300, 1e300, 1e300};
    for (const ComparisonRow* r : rs) {
      if (r->run->sim.status.code != ExitCode::ok) continue;
      for (int i = 0; i < 6; ++i) best_ise[i] = std::min(best_ise[i], r->run->metrics.ise[i]);
      for (int i = 0; i < 3; ++i) best_rmse[i] = std::min(best_rmse[i], r->run->metrics.rmse[i]);
    }
    for (const ComparisonRow* r : rs) {
      const bool ok = r->run->sim.status.code == ExitCode::ok;
      os << "| " << to_string(r->controller) << " | " << to_string(r->run->sim.status.code)
         << (ok ? "" : " (" + r->run->sim.status.reason + ")") << " |";
      for (int i = 0; i < 6; ++i) {
        const bool b = ok && r->run->metrics.ise[i] == best_ise[i];
        if (b) ++wins[sc][to_string(r->controller)];
        os << " " << (b ? "**" : "") << f(r->run->metrics.ise[i]) << (b ? "**" : "") << " |";
      }
      for (int i = 0; i < 3; ++i) {
        const bool b = ok && r->run->metrics.rmse[i] == best_rmse[i];
        os << " " << (b ? "**" : "") << f(r->run->metrics.rmse[i]) << (b ? "**" : "") << " |";
      }
      os << "\n";
    }
    os << "\nBest in bold (ok runs only). ISE in m²·s / rad²·s, RMSE in m; φ, θ against each controller's own "
          "attitude setpoint.\n\n";
    if (!figures.empty())
      os << "![" << sc << " position errors](" << figures << "/" << sc << "_position_errors.png)\n\n";
  }
  os << "### Who wins where\n\nNumber of the six states in which each controller has the lowest ISE:\n\n| scenario |";
  std::vector<std::string> ctls;
  for (const ComparisonRow& r : rows)
    if (std::find(ctls.begin(), ctls.end(), to_string(r.controller)) == ctls.end()) ctls.push_back(to_string(r.controller));
  for (const std::string& c : ctls) os << " " << c << " |";
  os << "\n|---|";
  for (std::size_t i = 0; i < ctls.size(); ++i) os << "---:|";
  os << "\n";
  for (const std::string& sc : scenarios) {
    os << "| " << sc << " |";
    for (const std::string& c : ctls) os << " " << wins[sc][c] << " |";
    os << "\n";
  }
  return os.str();
}

}  // namespace quadtrack
