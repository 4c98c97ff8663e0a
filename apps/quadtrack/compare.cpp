// `quadtrack compare`: every controller on every scenario, on equal terms.
#include <algorithm>
#include <cstdio>
#include <new>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "experiments/controllers.hpp"
#include "experiments/report_data.hpp"
#include "experiments/runner.hpp"
#include "io/compare_report.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"

#include <nlohmann/json.hpp>

namespace quadtrack {

namespace fs = std::filesystem;

int cmd_compare(const CompareOptions& o) {
  std::vector<std::string> controllers;
  {
    std::stringstream ss(o.controllers);
    for (std::string name; std::getline(ss, name, ',');) {
      try {
        const std::string c = controller_entry(name).name;
        if (std::find(controllers.begin(), controllers.end(), c) != controllers.end())
          throw std::invalid_argument("'" + name + "' is named twice");
        controllers.push_back(c);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("--controllers " + o.controllers + ": " + e.what());
      }
    }
    if (controllers.empty())
      throw std::invalid_argument("--controllers '" + o.controllers + "': name at least one controller, e.g. "
                                  "underactuated_hinf,cascade_pid");
  }
  std::vector<Scenario> scenarios;
  for (const std::string& f : o.scenarios) {
    scenarios.push_back(load_scenario(f, o.sets, /*every_controller=*/true));
    for (std::size_t i = 0; i + 1 < scenarios.size(); ++i)
      if (scenarios[i].name == scenarios.back().name)
        throw ConfigError(f + ": name '" + scenarios.back().name + "' is also the name of " + o.scenarios[i] +
                          "; compare writes runs/<name>__<controller>, so each scenario needs its own name");
  }
  std::vector<fs::path> inputs(o.scenarios.begin(), o.scenarios.end());
  if (!o.no_tune) inputs.push_back(o.tune_on);
  AtomicDirectory out(o.out_dir, "compare", inputs);  // refuses a directory that is not ours before any run
  const DocsDir docs(o.docs_dir, {"COMPARISON.md", "figures/compare/*"}, o.out_dir);  // and --docs pages that are not ours

  std::vector<BandwidthTuning> tunings;
  if (!o.no_tune) {
    const Scenario tuning = load_scenario(o.tune_on, o.sets, /*every_controller=*/true);
    for (const std::string& c : controllers) {
      if (controller_entry(c).tuning_key.empty()) continue;  // the registry says which controllers are tuned
      tunings.push_back(tune_bandwidth(tuning, c, o.threads));
      std::cout << "  tuned " << c << ": " << tunings.back().chosen_radps << " rad/s\n";
    }
  }
  auto bandwidth = [&](std::string c) {
    for (const BandwidthTuning& t : tunings)
      if (t.controller == c) return t.chosen_radps;
    return 0.0;
  };
  // One row per (scenario, variant, controller), in batch order; the run pointers are set once all ran.
  std::vector<Scenario> batch;
  std::vector<ComparisonRow> rows;
  std::map<std::string, std::vector<std::string>> not_flown;  // per scenario: vertices whose plant is invalid
  for (const Scenario& s : scenarios) {
    std::vector<std::string>& skipped = not_flown[s.name];
    const std::vector<ComparisonVariant> variants = comparison_variants(s, !o.no_vertices, &skipped);
    if (variants.size() > 1 || !skipped.empty())
      std::cout << "  " << s.name << ": as written and " << variants.size() - 1 << " vertices"
                << (skipped.empty() ? "" : " (" + std::to_string(skipped.size()) + " more not flown: no valid plant)") << "\n";
    for (const ComparisonVariant& var : variants) {
      for (std::string c : controllers) {
        Scenario v = with_controller(var.scenario, c, bandwidth(c));
        if (var.label == kAsWritten) {  // before any run: a controller these settings cannot build, named with the file
          try {
            (void)make_controller(v);
          } catch (const std::exception& e) {
            throw ConfigError(s.source_file + ": --controllers " + c + ": the controller cannot be built from these settings: " + e.what());
          }
        }
        batch.push_back(v);
        rows.push_back({s.name, c, nullptr, var.label, var.factors});
      }
    }
  }
  // Each run's files are written as soon as it ends and its record is then let go, so that compare holds
  // at most --threads records at once, however many runs it makes. Running out of memory is the machine's
  // failure, not a run's outcome: the first one ends the command (no further run starts).
  auto run_dir = [&](const ComparisonRow& l) {
    return out.staging() / "runs" / (l.scenario + (l.variant == kAsWritten ? "" : "__" + l.variant) + "__" + l.controller);
  };
  std::vector<RunOutput> runs(batch.size());
  parallel_for(batch.size(), o.threads, [&](std::size_t i) {
    try {
      RunOutput r = run_scenario(batch[i], Record::log_rate);
      const fs::path d = run_dir(rows[i]);
      fs::create_directories(d);
      write_run_files(d, r);
      std::vector<Sample>().swap(r.sim.record);  // its memory, not only its size
      runs[i] = std::move(r);
    } catch (const std::bad_alloc&) {
      char msg[400];
      std::snprintf(msg, sizeof msg,
                    "compare: out of memory while running %s (its record needs ~%.0f MiB: lower "
                    "simulation.log_rate_hz or duration_s, or fly fewer runs at once with a lower --threads)",
                    run_dir(rows[i]).filename().string().c_str(), record_bytes(batch[i], Record::log_rate) / 1048576.0);
      throw ResourceExhausted(msg);
    }
  });
  std::map<std::string, std::pair<int, int>> vertex_ok;  // "scenario / controller" → (settled, all)
  for (std::size_t i = 0; i < runs.size(); ++i) {
    ComparisonRow& row = rows[i];
    row.run = &runs[i];
    const std::string key = row.scenario + " / " + row.controller;
    if (row.variant == kAsWritten) {
      std::cout << "  " << key << ": " << outcome(runs[i]) << "\n";
    } else {
      auto& [ok, all] = vertex_ok[key];
      ok += tracks(runs[i]);
      ++all;
    }
  }
  for (const auto& [key, n] : vertex_ok) std::cout << "  " << key << " vertices: " << n.first << "/" << n.second << " settled\n";

  std::string figures;
  if (!o.no_figures) {
    bool ok = true;
    for (const Scenario& s : scenarios) {
      std::vector<std::string> args{"--out", (out.staging() / "figures").string(), "--prefix", s.name, "--title",
                                    s.name + ", " + plant_case(s)};
      for (std::string c : controllers)
        args.push_back(c + "=" + (out.staging() / "runs" / (s.name + "__" + c) / "trajectory.csv").string());
      ok = ok && run_python_tool(o.tools_dir + "/plot_run.py", args);
    }
    if (ok) figures = "figures"; else std::cerr << "warning: figures not drawn (needs python3-matplotlib)\n";
  }
  // The numbers once (compare.json); compare.md and docs/COMPARISON.md are its templates.
  nlohmann::json data = compare_data(rows, tunings, not_flown);
  data["figures_results"] = figures;
  data["figures_docs"] = figures.empty() ? "" : "figures/compare";
  const fs::path json_file = out.staging() / "compare.json";
  write_file_atomic(json_file, data.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  write_file_atomic(out.staging() / "compare.csv", compare_csv(rows));
  std::string why;
  const bool page = render_page(o.tools_dir, "compare.md.j2", json_file.string(), (out.staging() / "compare.md").string(), &why);
  if (!page) std::cerr << "warning: compare.md not written: " << why << " The numbers are in compare.json.\n";
  out.commit();
  if (docs.enabled()) {
    if (!figures.empty()) {
      for (const auto& e : fs::directory_iterator(fs::path(o.out_dir) / "figures")) {
        if (e.path().filename().string().find("_position_errors.png") == std::string::npos) continue;
        docs.copy_in(e.path(), "figures/compare/" + e.path().filename().string());
      }
    }
    const std::string committed = (fs::path(o.out_dir) / "compare.json").string();
    const fs::path page_file = docs.page("COMPARISON.md");
    if (!render_page(o.tools_dir, "COMPARISON.md.j2", committed, page_file.string(), &why))
      std::cerr << "warning: " << page_file.string() << " not written: " << why << "\n";
  }
  std::cout << "wrote " << o.out_dir << "/{compare.csv,compare.md,runs/,figures/}"
            << (o.docs_dir.empty() ? "" : " and " + o.docs_dir + "/COMPARISON.md") << "\n";
  return 0;
}

}  // namespace quadtrack
