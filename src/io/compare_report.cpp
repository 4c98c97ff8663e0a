// compare.csv and compare.md from finished comparison runs (experiments/compare.hpp).
#include "io/compare_report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

namespace quadtrack {

std::string compare_csv(const std::vector<ComparisonRow>& rows) {
  std::ostringstream os;
  os << "scenario,variant,factors,controller,status,status_reason";
  for (const char* n : kStateNames) os << ",ise_" << n;
  for (const char* n : kStateNames) os << ",rmse_" << n;
  os << "\n";
  os.precision(9);
  for (const ComparisonRow& r : rows) {
    os << r.scenario << "," << r.variant << ",";
    for (std::size_t p = 0; p < r.factors.size(); ++p) os << (p ? ";" : "") << r.factors[p].first << "=" << r.factors[p].second;
    os << "," << r.controller << "," << to_string(r.run->sim.status.code) << ",\""
       << r.run->sim.status.reason << "\"";
    for (double v : r.run->metrics.ise) os << "," << v;
    for (double v : r.run->metrics.rmse) os << "," << v;
    os << "\n";
  }
  return os.str();
}

namespace {

const std::string kWorstVertex = " (worst vertex)";

// Per controller, the worst ISE of each state over a scenario's vertices; bold marks the lowest worst
// case among the controllers that finished every vertex (a failed vertex makes the worst case unbounded).
template <class Fmt>
void vertex_table(std::ostringstream& os, const std::vector<ComparisonRow>& rows, const std::string& sc,
                  std::map<std::string, std::map<std::string, int>>& wins, Fmt& f) {
  std::vector<std::string> ctls, variants;
  const VertexFactors* factors = nullptr;  // the parameter names, from any vertex
  std::map<std::string, std::array<double, 6>> worst;
  std::map<std::string, int> ok, failed;
  std::map<std::string, std::string> first_failure;
  for (const ComparisonRow& r : rows) {
    if (r.scenario != sc || r.variant == "nominal") continue;
    const std::string c = r.controller;
    if (!worst.count(c)) {
      ctls.push_back(c);
      worst[c].fill(0.0);
    }
    if (std::find(variants.begin(), variants.end(), r.variant) == variants.end()) variants.push_back(r.variant);
    factors = &r.factors;
    if (r.run->sim.status.code == ExitCode::ok) {
      ++ok[c];
      for (int i = 0; i < 6; ++i) worst[c][i] = std::max(worst[c][i], r.run->metrics.ise[i]);
    } else if (failed[c]++ == 0) {
      first_failure[c] = r.variant + ": " + to_string(r.run->sim.status.code);
    }
  }
  if (ctls.empty()) return;
  std::array<double, 6> best;
  best.fill(1e300);
  for (const std::string& c : ctls)
    if (failed[c] == 0)
      for (int i = 0; i < 6; ++i) best[i] = std::min(best[i], worst[c][i]);
  os << "Over the " << variants.size() << " vertices of the uncertainty box (";
  for (std::size_t i = 0; i < factors->size(); ++i) os << (i ? ", " : "") << (*factors)[i].first;
  os << "; factors per vertex in compare.csv), worst ISE per state:\n\n| controller | vertices ok |";
  for (const char* n : kStateNames) os << " worst ISE " << n << " |";
  os << "\n|---|---|";
  for (int i = 0; i < 6; ++i) os << "---:|";
  os << "\n";
  for (const std::string& c : ctls) {
    os << "| " << c << " | " << ok[c] << "/" << variants.size()
       << (failed[c] ? " (first failure " + first_failure[c] + ")" : "") << " |";
    for (int i = 0; i < 6; ++i) {
      const bool b = failed[c] == 0 && worst[c][i] == best[i];
      if (b) ++wins[sc + kWorstVertex][c];
      os << " " << (b ? "**" : "") << f(worst[c][i]) << (b ? "**" : "") << " |";
    }
    os << "\n";
  }
  os << "\nWorst over the vertices that ended ok; bold only among controllers that finished all of them.\n\n";
  wins[sc + kWorstVertex];  // the row exists even if every controller failed somewhere
}

}  // namespace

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
      os << "| " << t.controller << " | " << f(t.target_position_ise) << " | " << f(t.chosen_radps) << " | "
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
      if (r.scenario == sc && r.variant == "nominal") rs.push_back(&r);
    wins[sc];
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
      os << "| " << r->controller << " | " << to_string(r->run->sim.status.code)
         << (ok ? "" : " (" + r->run->sim.status.reason + ")") << " |";
      for (int i = 0; i < 6; ++i) {
        const bool b = ok && r->run->metrics.ise[i] == best_ise[i];
        if (b) ++wins[sc][r->controller];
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
    vertex_table(os, rows, sc, wins, f);
  }
  os << "### Who wins where\n\nNumber of the six states in which each controller has the lowest ISE:\n\n| scenario |";
  std::vector<std::string> ctls;
  for (const ComparisonRow& r : rows)
    if (std::find(ctls.begin(), ctls.end(), r.controller) == ctls.end()) ctls.push_back(r.controller);
  for (const std::string& c : ctls) os << " " << c << " |";
  os << "\n|---|";
  for (std::size_t i = 0; i < ctls.size(); ++i) os << "---:|";
  os << "\n";
  for (const std::string& sc : scenarios) {
    for (const std::string& key : {sc, sc + kWorstVertex}) {
      if (!wins.count(key)) continue;
      os << "| " << key << " |";
      for (const std::string& c : ctls) os << " " << wins[key][c] << " |";
      os << "\n";
    }
  }
  return os.str();
}

}  // namespace quadtrack
