#include "experiments/compare.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "experiments/controllers.hpp"
#include "experiments/design.hpp"

namespace quadtrack {

Scenario with_controller(Scenario s, std::string type, double bw) {
  const ControllerEntry& e = controller_entry(type);
  s.controller = e.name;
  apply_controller_defaults(s);  // the rule of controller.defaults for this type (the file's was another's)
  if (bw > 0 && e.set_bandwidth) e.set_bandwidth(s, bw);
  return s;
}

std::vector<ComparisonVariant> comparison_variants(const Scenario& s, bool vertices, std::vector<std::string>* not_flown) {
  std::vector<ComparisonVariant> v{{kAsWritten, {}, s}};
  if (!vertices || s.uncertainty.empty()) return v;
  UncertaintySet box = s.uncertainty;
  box.sampling = Sampling::vertices;
  for (const UncertaintySample& sample : draw_samples(box)) {
    char label[32];
    std::snprintf(label, sizeof label, "vertex_%02d", sample.index);
    VertexFactors f;
    for (std::size_t p = 0; p < box.names.size(); ++p) f.emplace_back(box.names[p], sample.factors[p]);
    Scenario vs = apply_sample(s, box, sample);
    try {
      vs.plant_params().validate();  // the check `sweep` makes of each sample (invalid_config)
    } catch (const std::invalid_argument& e) {
      if (not_flown) not_flown->push_back(std::string(label) + ": " + e.what());
      continue;
    }
    v.push_back({label, f, std::move(vs)});
  }
  return v;
}

BandwidthTuning tune_bandwidth(const Scenario& tuning, std::string type, int threads) {
  BandwidthTuning t;
  t.controller = type;
  Scenario base = nominal_plant(tuning);
  base.disturbances.clear();
  auto pos_ise = [](const RunOutput& r) {
    return r.sim.status.code == ExitCode::ok ? r.metrics.ise[0] + r.metrics.ise[1] + r.metrics.ise[2] : 1e300;
  };
  t.target_position_ise = pos_ise(run_scenario(with_controller(base, "underactuated_hinf"), Record::none));
  std::vector<Scenario> grid;
  for (int k = 0; k < 25; ++k) grid.push_back(with_controller(base, type, 10.0 * std::pow(40.0, k / 24.0)));
  const std::vector<RunOutput> runs = run_scenarios(grid, threads, Record::none);
  double best = 1e300;
  const ControllerEntry& entry = controller_entry(type);
  if (!entry.bandwidth) throw std::invalid_argument(type + " has no bandwidth for the tuning protocol to set");
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const double bw = entry.bandwidth(grid[k]);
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

}  // namespace quadtrack
