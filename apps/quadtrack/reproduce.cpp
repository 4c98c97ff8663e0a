// `quadtrack reproduce`: every paper experiment the project has, with figures and RESULTS.md.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "experiments/runner.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "experiments/report_data.hpp"
#include "io/scenario_loader.hpp"
#include "experiments/tuning.hpp"

#include <nlohmann/json.hpp>

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

/// Runs tools/plot_run.py; returns the figure prefix relative to the results directory, or "" with `note`.
std::string draw(const std::string& python, const ReproduceOptions& o, const fs::path& staging,
                 const std::string& prefix, const std::string& title,
                 const std::vector<std::pair<std::string, std::string>>& runs, std::string& note) {
  if (python.empty()) return "";
  fs::create_directories(staging / "figures");
  // The prefix is the paper's experiment: each figure's title names the paper figure it stands beside.
  std::vector<std::string> args{"--out", (staging / "figures").string(), "--prefix", prefix, "--title", title,
                                "--paper", prefix};
  for (const auto& [label, dir] : runs) args.push_back(label + "=" + (staging / dir / "trajectory.csv").string());
  if (!run_python_tool(o.tools_dir + "/plot_run.py", args)) {
    note = "tools/plot_run.py failed (see its message above).";
    return "";
  }
  return "figures/" + prefix;
}

std::string vertex_label(double m, const Vector3d& j) {
  std::ostringstream os;
  os << m << ", " << j.x() << ", " << j.y() << ", " << j.z();
  return os.str();
}

}  // namespace

int cmd_reproduce(const ReproduceOptions& o) {
  const auto start = std::chrono::steady_clock::now();
  if (o.scenario_dir.empty())
    throw std::invalid_argument("cannot find the shipped scenarios (looked in $QUADTRACK_DATA_DIR and <bin>/../share/quadtrack); "
                                "pass --scenarios DIR or set QUADTRACK_DATA_DIR");
  const fs::path scen(o.scenario_dir);
  const Scenario helix = load_scenario((scen / "paper_helix.yaml").string());
  const Scenario helix0 = load_scenario((scen / "paper_helix_no_integral.yaml").string());
  const Scenario circle = load_scenario((scen / "paper_circle.yaml").string());
  const Scenario circle_b = load_scenario((scen / "paper_circle_baseline.yaml").string());
  // Refuses a directory that is not ours (or one holding the scenarios it reads) before any run, and
  // --docs pages and figures that are not ours.
  AtomicDirectory out(o.out_dir, "reproduce", {scen, o.tools_dir});
  const DocsDir docs(o.docs_dir, {"RESULTS.md", "figures/helix_*", "figures/circle_*"}, o.out_dir);

  // Named runs whose records are kept (CSV, figures).
  struct Named {
    std::string dir;
    Scenario scenario;
  };
  std::vector<Named> named = {{"paper_helix", helix}, {"paper_helix_no_integral", helix0}};
  const double lo = 0.6, hi = 1.4;
  for (const auto& [suffix, m] : {std::pair<std::string, double>{"nominal", 1.0}, {"plus40", hi}, {"minus40", lo}}) {
    for (const Scenario* s : {&circle, &circle_b}) {
      Scenario v = suffix == "nominal" ? nominal_plant(*s) : scaled_plant(*s, m, Vector3d::Constant(m));
      v.name = s->name + "_" + suffix;
      named.push_back({v.name, v});
    }
  }
  std::vector<Scenario> batch;
  for (const Named& n : named) batch.push_back(n.scenario);
  const std::vector<RunOutput> runs = run_scenarios(batch, o.threads, Record::full_rate);
  for (std::size_t i = 0; i < runs.size(); ++i)
    std::cout << "  " << named[i].dir << ": " << outcome(runs[i]) << ", wall time "
              << runs[i].wall_time_s << " s\n";

  // The vertices of the ±40 % box in (m, Ixx, Iyy, Izz), both controllers, metrics only. A vertex whose
  // plant fails the loader's checks (an inertia no rigid body has) is not flown, as sweep and compare do not.
  std::vector<Scenario> vertex_batch;
  std::vector<std::string> vertex_labels;
  std::vector<int> vertex_index;  // the vertex's number k in the box (bit i: factor i high)
  nlohmann::json vertices_not_flown = nlohmann::json::array();
  for (int k = 0; k < 16; ++k) {
    const double m = (k & 1) ? hi : lo;
    const Vector3d j((k & 2) ? hi : lo, (k & 4) ? hi : lo, (k & 8) ? hi : lo);
    const Scenario p = scaled_plant(circle, m, j), b = scaled_plant(circle_b, m, j);
    try {
      p.plant_params().validate();
    } catch (const std::invalid_argument& e) {
      vertices_not_flown.push_back({{"vertex", vertex_label(m, j)}, {"reason", e.what()}});
      continue;
    }
    vertex_labels.push_back(vertex_label(m, j));
    vertex_index.push_back(k);
    vertex_batch.push_back(p);
    vertex_batch.push_back(b);
  }
  const std::vector<RunOutput> vertex_runs = run_scenarios(vertex_batch, o.threads, Record::none);
  std::vector<ComparisonCase> vertex_cases;
  for (std::size_t k = 0; k < vertex_labels.size(); ++k)
    vertex_cases.push_back({vertex_labels[k], &vertex_runs[2 * k], &vertex_runs[2 * k + 1]});

  const BaselineTuning tuning = tune_baseline_z(circle, circle_b, 0.02, 1e-4, 1e3, o.threads);
  std::cout << "  tune-baseline: R_z = " << tuning.chosen_R_z << ", z ISE " << tuning.achieved_ise_z << " vs target "
            << tuning.target_ise_z << (tuning.matched ? " (matched)\n" : " (not matched: floor)\n");

  for (std::size_t i = 0; i < runs.size(); ++i) {
    fs::create_directories(out.staging() / named[i].dir);
    write_run_files(out.staging() / named[i].dir, runs[i]);
  }
  {
    std::ostringstream csv;
    csv << "vertex,mass_scale,Ixx_scale,Iyy_scale,Izz_scale,controller,status";
    for (const char* n : kStateNames) csv << ",ise_" << n;
    csv << "\n";
    for (std::size_t i = 0; i < vertex_runs.size(); ++i) {
      const Scenario& s = vertex_batch[i];
      csv << vertex_index[i / 2] << "," << s.plant.mass_scale << "," << s.plant.inertia_scale.x() << "," << s.plant.inertia_scale.y()
          << "," << s.plant.inertia_scale.z() << "," << s.controller << ","
          << to_string(vertex_runs[i].sim.status.code);
      for (int k = 0; k < 6; ++k) csv << "," << vertex_runs[i].metrics.ise[k];
      csv << "\n";
    }
    write_file_atomic(out.staging() / "vertices.csv", csv.str());
  }

  std::string note, python;
  if (o.no_figures) {
    note = "the run used --no-figures.";
  } else {
    python = find_python(&note);
  }
  const std::string helix_fig =
      draw(python, o, out.staging(), "helix", "Helix, " + plant_case(helix),
           {{"ω3 = 9", "paper_helix"}, {"ω3 = 0", "paper_helix_no_integral"}}, note);
  const std::string circle_fig =
      draw(python, o, out.staging(), "circle",
           "Circle, +40 % case, " + plant_case(scaled_plant(circle, hi, Vector3d::Constant(hi))),
           {{"underactuated_hinf", "paper_circle_plus40"}, {"fully_actuated_hinf_mpcxyz", "paper_circle_baseline_plus40"}},
           note);
  if (helix_fig.empty() || circle_fig.empty()) std::cerr << "warning: figures skipped: " << note << "\n";

  auto find = [&](const std::string& dir) -> const RunOutput& {
    for (std::size_t i = 0; i < named.size(); ++i)
      if (named[i].dir == dir) return runs[i];
    throw std::logic_error("reproduce: no run " + dir);
  };
  const std::vector<ComparisonCase> cases = {
      {"nominal", &find("paper_circle_nominal"), &find("paper_circle_baseline_nominal")},
      {"+40 %", &find("paper_circle_plus40"), &find("paper_circle_baseline_plus40")},
      {"−40 %", &find("paper_circle_minus40"), &find("paper_circle_baseline_minus40")}};
  // Transient against steady state: each Table 2 case again, scored over [0, 5] s and [5, end] (the
  // metrics window keys), metrics only. The whole-run ISE is their sum (one trapezoid rule).
  const double split_s = 5.0;
  std::vector<Scenario> split_batch;
  for (const char* dir : {"paper_circle_nominal", "paper_circle_baseline_nominal", "paper_circle_plus40",
                          "paper_circle_baseline_plus40", "paper_circle_minus40", "paper_circle_baseline_minus40"}) {
    const Scenario* base = nullptr;
    for (const Named& n : named)
      if (n.dir == dir) base = &n.scenario;
    for (const auto& [from, to] : {std::pair{0.0, split_s}, std::pair{split_s, -1.0}}) {
      Scenario v = *base;
      v.metrics_window_start_s = from;
      v.metrics_window_end_s = to;
      split_batch.push_back(v);
    }
  }
  const std::vector<RunOutput> split_runs = run_scenarios(split_batch, o.threads, Record::none);
  nlohmann::json split = nlohmann::json::array();
  {
    const char* labels[] = {"nominal", "+40 %", "−40 %"};
    for (int k = 0; k < 3; ++k) {
      // split_runs: [proposed 0–5, proposed 5–end, baseline 0–5, baseline 5–end] per case
      const RunOutput* r = &split_runs[4 * k];
      nlohmann::json windows = nlohmann::json::array();
      for (int w = 0; w < 2; ++w) {
        const ComparisonCase c{labels[k], &r[w], &r[2 + w]};
        windows.push_back({{"from_s", w == 0 ? 0.0 : split_s}, {"to_s", w == 0 ? split_s : circle.duration_s},
                           {"proposed", r[w].metrics.ise}, {"baseline", r[2 + w].metrics.ise},
                           {"ratio", ise_ratios(c)}});
      }
      split.push_back({{"label", labels[k]}, {"windows", windows}});
    }
  }

  // The numbers once, as JSON; the pages are its templates (tools/templates/RESULTS.md.j2, table2.md.j2).
  nlohmann::json report;
  report["helix"] = helix_data(find("paper_helix"), find("paper_helix_no_integral"));
  {
    // The convergence row's overshoot is the attitude prefilter's as much as the MPC's: the helix's first
    // 5 s again with the prefilter slower, faster and off (every other key as shipped).
    const Scenario* helix_s = nullptr;
    for (const Named& n : named)
      if (n.dir == "paper_helix") helix_s = &n.scenario;
    std::vector<Scenario> probe;
    std::vector<nlohmann::json> labels;
    for (double w : {5.0, 20.0, 0.0}) {
      Scenario v = *helix_s;
      v.duration_s = 5.0;
      if (w > 0) v.outer.prefilter_bandwidth_radps = w;
      else v.outer.prefilter = false;
      probe.push_back(v);
      labels.push_back(w > 0 ? nlohmann::json(w) : nlohmann::json(nullptr));
    }
    const std::vector<RunOutput> pr = run_scenarios(probe, o.threads, Record::full_rate);
    nlohmann::json rows = nlohmann::json::array();
    for (std::size_t k = 0; k < pr.size(); ++k) {
      nlohmann::json row = x_overshoot(pr[k]);
      row["prefilter_bandwidth_radps"] = labels[k];  // null: the prefilter off
      row["status"] = to_string(pr[k].sim.status.code);
      rows.push_back(row);
    }
    report["helix"]["claims"]["convergence"]["shipped_prefilter_radps"] =
        helix_s->outer.prefilter ? nlohmann::json(helix_s->outer.prefilter_bandwidth_radps) : nlohmann::json(nullptr);
    report["helix"]["claims"]["convergence"]["prefilter_probe"] = rows;
  }
  report["circle"] = circle_data(cases, tuning, circle_b.outer_z.R, ratio_spread(vertex_cases));
  report["circle"]["vertices_not_flown"] = vertices_not_flown;
  report["circle"]["split"] = split;
  {
    // The steps on z inside the 5–end window: what the window's z ratio is the response to.
    nlohmann::json z_steps = nlohmann::json::array();
    for (const Disturbance& d : circle.disturbances)
      if (d.type == DisturbanceType::step && d.force_n.z() != 0 && d.t_s >= split_s && d.t_s < circle.duration_s)
        z_steps.push_back({{"t_s", d.t_s}, {"force_n", d.force_n.z()}});
    report["circle"]["split_z_steps"] = z_steps;
  }
  report["figures"] = {{"helix", helix_fig}, {"circle", circle_fig}, {"note", note}};
  const fs::path data = out.staging() / "report.json";
  write_file_atomic(data, report.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
  std::string why;
  const bool pages = render_page(o.tools_dir, "RESULTS.md.j2", data.string(), (out.staging() / "RESULTS.md").string(), &why) &&
                     render_page(o.tools_dir, "table2.md.j2", data.string(), (out.staging() / "table2.md").string(), &why);
  if (!pages) std::cerr << "warning: RESULTS.md not written: " << why << " The numbers are in report.json.\n";
  out.commit();

  if (docs.enabled()) {
    if (fs::exists(fs::path(o.out_dir) / "figures")) {
      for (const auto& entry : fs::directory_iterator(fs::path(o.out_dir) / "figures"))
        docs.copy_in(entry.path(), "figures/" + entry.path().filename().string());
    }
    if (pages) docs.copy_in(fs::path(o.out_dir) / "RESULTS.md", "RESULTS.md");
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << "wrote " << o.out_dir << "/RESULTS.md" << (o.docs_dir.empty() ? "" : " and " + o.docs_dir + "/RESULTS.md")
            << " in " << wall << " s\n";
  return 0;
}

int cmd_tune_baseline(const TuneOptions& o) {
  const Scenario proposed = load_scenario(o.proposed, o.sets);
  const Scenario baseline = load_scenario(o.baseline, o.sets);
  const BaselineTuning t = tune_baseline_z(proposed, baseline, o.tolerance, o.r_min, o.r_max, o.threads);
  if (o.json) {
    nlohmann::json j;
    j["target_ise_z"] = t.target_ise_z;
    j["tolerance"] = t.tolerance;
    j["range_R_z"] = {t.R_min, t.R_max};
    j["Q_z_diag"] = {t.Q_z_diag[0], t.Q_z_diag[1], t.Q_z_diag[2]};
    j["chosen_R_z"] = t.chosen_R_z;
    j["achieved_ise_z"] = t.achieved_ise_z;
    j["matched"] = t.matched;
    j["floor_ise_z"] = t.floor_ise_z;
    j["relative_gap"] = t.relative_gap();
    nlohmann::json pts = nlohmann::json::array();
    for (const TuningPoint& p : t.evaluated) pts.push_back({{"R_z", p.R_z}, {"ise_z", p.ise_z}, {"status", to_string(p.status)}});
    j["evaluated"] = pts;
    std::cout << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    return 0;
  }
  std::cout << "target: proposed controller's z ISE on the nominal plant = " << t.target_ise_z << "\n"
            << "search: R_z in [" << t.R_min << ", " << t.R_max << "], Q_z = [" << t.Q_z_diag.transpose()
            << "], tolerance " << 100 * t.tolerance << " %\n\n     R_z        z ISE   status\n";
  for (const TuningPoint& p : t.evaluated) {
    char line[128];
    std::snprintf(line, sizeof line, "  %10.4g  %10.5g   %s\n", p.R_z, p.ise_z, to_string(p.status).c_str());
    std::cout << line;
  }
  std::cout << "\nchosen R_z = " << t.chosen_R_z << " (z ISE " << t.achieved_ise_z << ", gap "
            << 100 * t.relative_gap() << " %): " << (t.matched ? "matched" : "NOT matched; floor " + std::to_string(t.floor_ise_z))
            << "\nfreeze it with: controller.outer.R_z: " << t.chosen_R_z << "\n";
  return 0;
}

}  // namespace quadtrack
