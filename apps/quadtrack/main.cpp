// quadtrack — command-line front end. I/O, the clock and process exit codes live here and in io/;
// the library layers below stay pure.
//
// Exit codes: 0 the command completed (a diverged run is a completed run: see its status),
//             2 invalid input (scenario, option, override), 1 internal failure.
#include <CLI/CLI.hpp>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "commands.hpp"
#include "experiments/report_data.hpp"
#include "experiments/runner.hpp"
#include "experiments/timing.hpp"
#include "experiments/controllers.hpp"
#include "model/presets.hpp"
#include "io/mat_file.hpp"
#include "io/outputs.hpp"
#include "io/pil.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "experiments/schema.hpp"
#include "experiments/campaign.hpp"
#include "io/scenario_writer.hpp"
#include "sim/interrupt.hpp"

namespace qt = quadtrack;

namespace quadtrack {

std::string data_dir() {
  static const std::string dir = [] {
    namespace fs = std::filesystem;
    if (const char* env = std::getenv("QUADTRACK_DATA_DIR"); env && *env) return std::string(env);
    std::error_code ec;
    const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) {
      const fs::path share = exe.parent_path().parent_path() / "share" / "quadtrack";
      if (fs::is_directory(share / "scenarios", ec)) return share.string();
    }
    return std::string();
  }();
  return dir;
}

std::optional<long> parse_whole_number(const std::string& v) {
  if (v.empty() || v.size() > 12 || v.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
  if (v.size() > 1 && v[0] == '0') return std::nullopt;
  return std::stol(v);
}

std::string all_controller_names() {
  std::string list;
  for (const ControllerEntry& e : registered_controllers())
    if (e.implements.empty()) list += (list.empty() ? "" : ",") + e.name;  // each law once, not each build of it
  return list;
}

std::string data_path(const std::string& sub) {
  const std::string d = data_dir();
  return d.empty() ? std::string() : d + "/" + sub;
}

int cmd_python_page(const std::string& tool, const std::vector<std::string>& args) {
  std::string why;
  const std::string python = find_python(&why);
  if (python.empty()) throw OutputError(tool + " needs Python with matplotlib: " + why);
  std::vector<std::string> argv{python, data_path("tools") + "/" + tool};
  argv.insert(argv.end(), args.begin(), args.end());
  const int code = run_process(argv);
  return code == 0 ? 0 : code == 2 ? 2 : 1;  // the tool has printed why
}

}  // namespace quadtrack

namespace {

/// Numbers on the command line parse strictly: CLI11 alone reads "010" as octal 8 and "0x2" as hex.
/// A whole number is decimal digits only; a real number is a plain decimal (with an optional exponent).
const CLI::Validator kWholeNumber(
    [](const std::string& v) {
      return qt::parse_whole_number(v) ? std::string() : "expected a whole decimal number, got '" + v + "'";
    },
    "UINT");
const CLI::Validator kRealNumber(
    [](const std::string& v) {
      static const std::regex plain(R"([+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?)");
      return std::regex_match(v, plain) ? std::string() : "expected a decimal number, got '" + v + "'";
    },
    "NUMBER");

/// --threads: more than the CPUs is allowed (results do not depend on it), but not more thread stacks than
/// the address-space limit leaves room for (experiments/runner.hpp thread_limit), refused before any work.
const CLI::Validator kThreadBudget(
    [](const std::string& v) {
      const std::optional<long> n = qt::parse_whole_number(v);
      if (!n) return std::string();  // kWholeNumber says what is wrong
      return qt::thread_count_problem(*n).value_or(std::string());
    },
    "");
const char* const kThreadsHelp =
    "Runs in parallel (results do not depend on it; more than the CPUs is allowed). Under an address-space "
    "limit (ulimit -v) a count whose thread stacks would not fit is refused before any run";

/// A validator from a range of the scenario schema's kind (experiments/schema.hpp), with the loader's
/// wording: "got '-1', expected a finite number > 0 [m]". Runs after kWholeNumber or kRealNumber.
CLI::Validator within(const qt::Range& r, const std::string& unit = "") {
  return CLI::Validator(
      [r, unit](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !r.admits(v))
          return "got '" + text + "', expected " + r.expected(unit);
        return std::string();
      },
      r.table());
}

struct TimingOptions {
  bool on = false;
  double budget_fraction = 0.1;
  bool no_figures = false;
  bool mat = false;               ///< --mat (or simulation.mat: true): also write trajectory.mat
  std::string mat_version = "5";  ///< --mat-version
};

int cmd_run(const std::string& file, const std::string& out, const std::vector<std::string>& sets, bool no_log,
            const TimingOptions& timing) {
  const qt::Scenario s = qt::load_scenario(file, sets);
  qt::check_campaign(s);  // refused as validate and sweep refuse it, though run flies no sample
  const bool mat = timing.mat || s.write_mat;
  const qt::MatVersion mat_version = qt::parse_mat_version(timing.mat_version);
  if (mat && !qt::mat_supported())
    throw qt::OutputError("--mat: this quadtrack was built without libmatio (Debian: apt-get install libmatio-dev, then rebuild)");
  // The name was validated as a plain file name by the loader, so the default stays under results/.
  const std::string dir = out.empty() ? ("results/" + s.name) : out;
  qt::AtomicDirectory target(dir, "run", {file});  // refuses a directory that is not ours before flying
  // The log streams into the staging directory as the run goes: memory does not grow with the run.
  std::optional<qt::CsvLogSink> csv;
  if (!no_log) csv.emplace(target.staging() / "trajectory.csv", qt::log_every(s));
  std::optional<qt::MatLogSink> mat_rows;
  if (mat)
    mat_rows.emplace(qt::log_every(s), static_cast<std::size_t>(std::ceil(s.duration_s * s.log_rate_hz)) + 2);
  std::vector<qt::StepSink*> sinks;
  if (csv) sinks.push_back(&*csv);
  if (mat_rows) sinks.push_back(&*mat_rows);
  qt::FanOutSink both(sinks);
  qt::StepSink* log = sinks.empty() ? nullptr : sinks.size() == 1 ? sinks.front() : &both;
  std::optional<qt::UpdateTiming> timer;
  if (timing.on) {
    const auto ctl = qt::make_controller(s);
    timer.emplace(ctl->loops(), ctl->period_s(), timing.budget_fraction);  // fixed memory, whatever the duration
  }
  const qt::RunOutput run = qt::run_scenario(s, qt::Record::none, log, timer ? &*timer : nullptr);
  if (csv) csv->close();
  qt::write_run_files(target.staging(), run, false);
  if (mat_rows)
    qt::write_mat_file(target.staging() / "trajectory.mat", mat_version, "trajectory", mat_rows->columns(), "metrics",
                       qt::metrics_json(run), "scenario", qt::scenario_to_yaml(s));
  if (timer) {
    nlohmann::json t = timer->report();
    t["controller"] = s.controller;
    t["scenario"] = s.name;
    qt::write_file_atomic(target.staging() / "timing.json", t.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    if (!timing.no_figures && !qt::run_python_tool(qt::data_path("tools") + "/plot_timing.py", {target.staging().string()}))
      std::cerr << "warning: timing figure not drawn (needs python3-matplotlib)\n";
    for (const auto& lp : t["loops"])
      std::cout << "  " << lp["name"].get<std::string>() << ": " << lp["calls"] << " calls, p50 " << lp["p50_ns"] << " ns, p99 "
                << lp["p99_ns"] << " ns, p99.9 " << lp["p999_ns"] << " ns, max " << lp["max_ns"] << " ns, "
                << lp["overruns"] << " over the budget of " << lp["budget_ns"].get<double>() << " ns\n";
  }
  target.manifest() = qt::run_manifest(run, "run");
  target.commit();
  std::cout << s.name << ": " << qt::outcome(run);  // docs/conventions.md, "Outcomes"
  if (!run.sim.status.reason.empty())
    std::cout << " (" << run.sim.status.reason << " at t = " << run.sim.status.time_s << " s)";
  std::cout << ", wall time " << run.wall_time_s << " s\n  ISE";
  for (int i = 0; i < 6; ++i) std::cout << "  " << qt::kStateNames[i] << " " << run.metrics.ise[i];
  std::cout << "\n  wrote " << dir << (no_log ? "/{metrics.json,scenario.yaml" : "/{trajectory.csv,metrics.json,scenario.yaml")
            << (mat_rows ? ",trajectory.mat" : "") << (timer ? ",timing.json}\n" : "}\n");
  return 0;
}

int cmd_validate(const std::string& file, const std::vector<std::string>& sets) {
  const qt::Scenario s = qt::load_scenario(file, sets);
  // Build everything a run builds (DARE, gains, reference) so that validate catches what run would.
  // The loader has built the controller and the reference once already (DARE, gains, spline).
  qt::check_campaign(s);  // as sweep checks it: a campaign in which no sample can fly
  std::cout << file << ": ok (" << s.name << ", " << qt::to_string(s.reference.type) << ", "
            << s.duration_s << " s)\n";
  return 0;
}

}  // namespace

/// The positional scenario file and the repeatable --set of a command that reads one scenario.
static void add_scenario_options(CLI::App* cmd, std::string& file, std::vector<std::string>& sets,
                          const std::string& what = "Scenario YAML file") {
  cmd->add_option("scenario", file, what)->required();
  cmd->add_option("--set", sets, "Override a scenario key: KEY=VALUE (repeatable)");
}

namespace {

extern "C" void on_stop_signal(int signal) {
  int none = 0;  // the first signal is the one reported; a second Ctrl-C changes nothing
  qt::interrupt_signal().compare_exchange_strong(none, signal);
}

/// Ctrl-C, SIGTERM (a scheduler's time limit) and SIGHUP set the stop flag that every long loop polls
/// (sim/interrupt.hpp); SIGPIPE is ignored so that a closed stdout is a write error, reported below.
void install_interrupt_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
}

}  // namespace

int main(int argc, char** argv) {
  // The tools this binary runs (tools/safeio.py) ask it, and no other build, what they may replace.
  {
    std::error_code ec;
    const std::filesystem::path self = std::filesystem::canonical("/proc/self/exe", ec);
    if (!ec) ::setenv("QUADTRACK_BIN", self.c_str(), 1);
  }
  CLI::App app{"quadtrack: robust quadrotor path tracking (Raffo, Ortega, Rubio: MPCxy + underactuated "
               "nonlinear H-infinity), simulated, measured and compared."};
  app.require_subcommand(1);
  app.set_version_flag("--version", "quadtrack " + quadtrack::quadtrack_version() + " (" + quadtrack::quadtrack_describe() + ")");

  std::string file, out;
  std::vector<std::string> sets;
  bool no_log = false;
  TimingOptions timing;

  auto* run = app.add_subcommand("run", "Simulate one scenario; writes DIR/trajectory.csv, DIR/metrics.json, "
                                        "DIR/scenario.yaml (the resolved scenario) and DIR/quadtrack.json (the manifest).");
  run->add_option("scenario", file, "Scenario YAML file")->required();
  run->add_option("--out", out, "Output directory (default: results/<scenario name>); an existing one is replaced only if "
                                 "it is a quadtrack result (has a quadtrack.json) or empty");
  run->add_option("--set", sets, "Override a scenario key: KEY=VALUE with a dotted key, e.g. "
                                 "controller.inner.omega3=0 (repeatable)");
  run->add_flag("--no-log", no_log, "Do not write trajectory.csv (the metrics are the same to the last bit: they are "
                                   "accumulated from every integration step either way)");
  run->add_flag("--timing", timing.on, "Time every controller update and each of its loops with a steady clock; write "
                                       "DIR/timing.json (p50/p99/p99.9/max in ns, overruns of the budget per loop) and "
                                       "DIR/figures/timing.png. Off, it costs nothing.");
  run->add_option("--timing-budget", timing.budget_fraction, "Budget of each loop as a fraction of its period")
      ->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0, 1)));
  run->add_flag("--no-figures", timing.no_figures, "Skip the timing figure");
  run->add_flag("--mat", timing.mat, "Also write DIR/trajectory.mat for MATLAB, Octave or scipy: struct trajectory (a column "
                                     "per trajectory.csv column), struct metrics (metrics.json), char scenario (the "
                                     "resolved YAML); also set by simulation.mat: true");
  run->add_option("--mat-version", timing.mat_version, "MAT-file version: 5 (every reader) or 7.3 (HDF5, for files over 2 GB)")
      ->capture_default_str()->check(CLI::IsMember({"5", "7.3"}));

  auto* validate = app.add_subcommand("validate", "Check a scenario (and its overrides) without running it.");
  add_scenario_options(validate, file, sets);

  qt::ReproduceOptions rep;
  auto* reproduce = app.add_subcommand(
      "reproduce", "Run every paper experiment the project has, draw the paper's figures and write "
                   "RESULTS.md (into --out, and into --docs when given).");
  reproduce->add_option("--out", rep.out_dir, "Results directory")->capture_default_str();
  reproduce->add_option("--docs", rep.docs_dir, "Also write DIR/RESULTS.md and DIR/figures/ (e.g. docs)");
  reproduce->add_option("--scenarios", rep.scenario_dir, "Where the paper scenarios are")->capture_default_str();
  reproduce->add_flag("--no-figures", rep.no_figures, "Skip the matplotlib figures");
  reproduce->add_option("--threads", rep.threads, kThreadsHelp)
      ->capture_default_str()->check(kWholeNumber)->check(within(qt::integer_in(1, 256)))->check(kThreadBudget);

  qt::TuneOptions tune;
  auto* tune_cmd = app.add_subcommand(
      "tune-baseline",
      "The tuning protocol for the baseline's altitude weight R_z: on the nominal plant, match the "
      "baseline's z ISE to the proposed controller's (grid over [R_min, R_max], then bisection).");
  tune_cmd->add_option("proposed", tune.proposed, "Scenario flown by underactuated_hinf")->required();
  tune_cmd->add_option("baseline", tune.baseline, "Scenario flown by fully_actuated_hinf_mpcxyz")->required();
  tune_cmd->add_option("--set", tune.sets, "Override a key in both scenarios: KEY=VALUE (repeatable)");
  tune_cmd->add_option("--tolerance", tune.tolerance, "Relative ISE match")->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0)));
  tune_cmd->add_option("--r-min", tune.r_min, "Smallest R_z searched")->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0)));
  tune_cmd->add_option("--r-max", tune.r_max, "Largest R_z searched")->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0)));
  tune_cmd->add_option("--threads", tune.threads, kThreadsHelp)
      ->capture_default_str()->check(kWholeNumber)->check(within(qt::integer_in(1, 256)))->check(kThreadBudget);
  tune_cmd->add_flag("--json", tune.json, "Print the result as JSON");

  bool gains_json = false;
  auto* gains = app.add_subcommand("gains", "Print the H-infinity design of a scenario (T, X, Y, Z, gamma) and the hover "
                                            "gains K_D, K_P, K_I per channel with the closed-loop poles; for a cascade_pid or "
                                            "geometric_se3 scenario, the gains its bandwidth rule derives.");
  add_scenario_options(gains, file, sets);
  gains->add_flag("--json", gains_json, "Print as JSON");

  qt::DesignOptions des;
  auto* design = app.add_subcommand(
      "design", "Choose the inner loop's H-infinity weights (omega1, omega2, omega3, omega_u per channel, gamma) for the "
                "scenario's vehicle: the step response from the error envelope stays within the actuator's authority at "
                "hover, the poles within the motor lag's and the loop rate's limits, and the Theorem's conditions hold. "
                "Prints the gains' poles and the margin to authority per channel (docs/CONTROLLERS.md). For underactuated_hinf on a "
                "vehicle that is not the paper's it also recommends the outer loop's settings the file does not give "
                "(controller.outer.attitude_update: inner_feedforward and, with it, reference_thrust: tilted and drag_feedforward: true).");
  add_scenario_options(design, des.scenario, des.sets);
  // At most 10 (m or rad): the design's weights scale as (budget / envelope)^(1/2), and from 100 m the
  // Theorem's conditions fail in the paper's vehicle (at 1e300 the weights underflow to an unstable loop).
  design->add_option("--envelope", des.envelope, "Error envelope: z [m], phi, theta, psi [rad]")
      ->expected(4)->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0, 10)));
  design->add_option("--authority-fraction", des.authority_fraction, "Share of the authority the envelope may demand, in (0, 1]")
      ->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0, 1)));
  design->add_option("--lag-fraction", des.lag_fraction, "Fastest pole <= this / motor time constant (1: 45 deg phase margin)")
      ->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0)));
  design->add_option("--rate-fraction", des.rate_fraction, "Fastest pole <= this x inner-loop rate [rad/s per Hz]")
      ->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0)));
  design->add_option("--write", des.write, "Write the scenario with the designed weights (controller.inner.channel_weights) and the recommended outer settings to this YAML file");
  design->add_flag("--json", des.json, "Print as JSON");

  qt::L2Options l2;
  auto* l2cmd = app.add_subcommand(
      "l2gain", "Measure the L2 gain from d to the cost variable zeta (eq. 20) with steps, swept sinusoids, "
                "band-limited noise and a worst-case search, for (a) the error dynamics of eq. 18 and (b) the "
                "nonlinear loop; compare with gamma.");
  add_scenario_options(l2cmd, l2.scenario, l2.sets, "Scenario YAML file (its vehicle and controller.inner)");
  l2cmd->add_option("--out", l2.out_dir, "Output directory")->capture_default_str();
  l2cmd->add_option("--docs", l2.docs_dir, "Also write DIR/HINF.md and DIR/figures/l2gain.png");
  l2cmd->add_option("--seed", l2.seed, "Seed of the random signals")->capture_default_str()->check(kWholeNumber);
  l2cmd->add_flag("--no-figures", l2.no_figures, "Skip the matplotlib figure");

  qt::CompareOptions cmp;
  auto* compare = app.add_subcommand(
      "compare", "Fly every controller on every scenario with the same plant, actuator limits and disturbances "
                 "(as written and, where a scenario has an uncertainty set, at every vertex of it); tune the field "
                 "controllers' bandwidths first (see --no-tune); write compare.csv, compare.md, the runs and "
                 "overlay figures.");
  compare->add_option("scenarios", cmp.scenarios, "Scenario YAML files")->required();
  compare->add_option("--controllers", cmp.controllers, "Comma-separated controller types")->capture_default_str();
  compare->add_option("--set", cmp.sets, "Override a key in every scenario: KEY=VALUE (repeatable)");
  compare->add_option("--out", cmp.out_dir, "Output directory")->capture_default_str();
  compare->add_option("--docs", cmp.docs_dir, "Also write DIR/COMPARISON.md and DIR/figures/compare/");
  compare->add_option("--tune-on", cmp.tune_on, "Scenario of the bandwidth-tuning protocol")->capture_default_str();
  compare->add_flag("--no-tune", cmp.no_tune, "Use the scenarios' own bandwidths");
  compare->add_flag("--no-vertices", cmp.no_vertices, "Fly only the scenarios as written, not the vertices of their uncertainty sets");
  compare->add_flag("--no-figures", cmp.no_figures, "Skip the matplotlib figures");
  compare->add_option("--threads", cmp.threads, kThreadsHelp)
      ->capture_default_str()->check(kWholeNumber)->check(within(qt::integer_in(1, 256)))->check(kThreadBudget);

  qt::SweepOptions sw;
  auto* sweep = app.add_subcommand(
      "sweep", "Run a scenario's uncertainty campaign (its `uncertainty` section) on T threads; writes runs.csv, "
               "summary.json (mean, median, P95, worst, CVaR95 per state; failures with a Clopper-Pearson 95 % "
               "interval), sweep.yaml and figures. Results are bit-identical for a seed whatever T or the shards. "
               "Ctrl-C stops cleanly, keeping the finished runs (exit 130).");
  add_scenario_options(sweep, sw.scenario, sw.sets, "Scenario YAML file with an uncertainty section");
  sweep->add_option("--samples", sw.samples, "Number of samples (lhs, monte_carlo)")->check(kWholeNumber)->check(within(qt::field("uncertainty.samples").range));
  sweep->add_option("--sampling", sw.sampling, "vertices, lhs or monte_carlo");
  sweep->add_option("--seed", sw.seed, "Seed of the sample draw")->check(kWholeNumber)->check(within(qt::field("uncertainty.seed").range));
  sweep->add_option("--threads", sw.threads, kThreadsHelp)->capture_default_str()->check(kWholeNumber)->check(within(qt::integer_in(1, 256)))->check(kThreadBudget);
  sweep->add_option("--shard", sw.shard, "Run the K-th of N disjoint slices (K/N), for job arrays")->capture_default_str();
  sweep->add_option("--out", sw.out_dir, "Output directory")->capture_default_str();
  sweep->add_flag("--no-figures", sw.no_figures, "Skip the figures");
  sweep->add_flag("--mat", sw.mat, "Also write runs.mat: struct runs (a column per runs.csv column), struct summary "
                                   "(summary.json), char sweep (the resolved scenario)");
  sweep->add_option("--mat-version", sw.mat_version, "MAT-file version: 5 or 7.3 (HDF5, for large campaigns)")
      ->capture_default_str()->check(CLI::IsMember({"5", "7.3"}));

  std::vector<std::string> view_dirs;
  std::string view_out;
  auto* view = app.add_subcommand(
      "view", "Write a self-contained interactive HTML page (plotly, works offline) of a run, compare or sweep directory: "
              "a 3-D path, linked time series with disturbance steps and saturation marked, and the metrics; with several "
              "directories, DIR/view.html for each and an index page at --out. A long run is decimated: each trace keeps at "
              "most 5000 points (tools/view.py MAX_POINTS), every bucket's min and max, so a spike stays drawn; the page "
              "says so (the page of a 3,000 s run at 100 Hz is 10 MB, not 126 MB).");
  view->add_option("dirs", view_dirs, "Result directories (of run, compare or sweep)")->required();
  view->add_option("--out", view_out, "The page (one directory: default DIR/view.html) or the index (several: default "
                                      "report.html)");

  std::string anim_dir, anim_out, anim_size = "960x720";
  double anim_speed = 1.0, anim_start = 0.0, anim_end = -1.0;
  int anim_fps = 25;
  auto* animate = app.add_subcommand(
      "animate", "Render a run as a video: the vehicle's arms and rotors at the true attitude, the reference path and the "
                 "flown trail, at real time by default (MP4 needs ffmpeg; GIF needs only matplotlib).");
  animate->add_option("dir", anim_dir, "A run directory with trajectory.csv")->required();
  animate->add_option("--out", anim_out, "flight.mp4 or flight.gif (default: DIR/flight.mp4 with ffmpeg, else DIR/flight.gif)");
  animate->add_option("--speed", anim_speed, "Playback speed as a multiple of real time")
      ->capture_default_str()->check(kRealNumber)->check(within(qt::number_in(1e-3, 1e3)));
  animate->add_option("--fps", anim_fps, "Frames per second of the video")->capture_default_str()->check(kWholeNumber)
      ->check(within(qt::integer_in(1, 240)));
  animate->add_option("--size", anim_size, "Frame size WxH in pixels")->capture_default_str();
  // Times of a run are >= 0; --end's default (-1, "the end of the run") is never a value a user can give.
  animate->add_option("--start", anim_start, "First time drawn [s]")->capture_default_str()->check(kRealNumber)
      ->check(within(qt::number_in(0, 1e12), "s"));
  animate->add_option("--end", anim_end, "Last time drawn [s] (default: the end of the run)")->check(kRealNumber)
      ->check(within(qt::number_in(0, 1e12), "s"));

  qt::SensitivityOptions sen;
  auto* sensitivity = app.add_subcommand(
      "sensitivity", "Fly the circle comparison (both controllers, +40 % and nominal plants) and the helix (omega3 = 9 "
                     "and 0) under each setting the paper leaves open, one at a time over its plausible range and in a "
                     "2^3 factorial over the three that matter most; test hypotheses for the paper's phi/theta ratios; "
                     "write sensitivity.json, SENSITIVITY.md and a tornado figure (docs/SENSITIVITY.md).");
  sensitivity->add_option("proposed", sen.proposed, "The proposed controller's circle scenario (paper_circle.yaml)")
      ->required()->check(CLI::ExistingFile);
  sensitivity->add_option("baseline", sen.baseline, "The baseline's circle scenario (paper_circle_baseline.yaml)")
      ->required()->check(CLI::ExistingFile);
  sensitivity->add_option("--helix", sen.helix, "The helix scenario with integral action")->capture_default_str();
  sensitivity->add_option("--helix-off", sen.helix_off, "The helix scenario without it (omega3 = 0)")->capture_default_str();
  sensitivity->add_option("--set", sen.sets, "Override a key in every scenario first: KEY=VALUE (repeatable)");
  sensitivity->add_option("--out", sen.out_dir, "Output directory")->capture_default_str();
  sensitivity->add_option("--docs", sen.docs_dir, "Also write DIR/SENSITIVITY.md and DIR/figures/sensitivity_tornado.png");
  sensitivity->add_flag("--no-figures", sen.no_figures, "Skip the tornado figure");
  sensitivity->add_option("--threads", sen.threads, kThreadsHelp)
      ->capture_default_str()->check(kWholeNumber)->check(within(qt::integer_in(1, 256)))->check(kThreadBudget);

  bool controllers_json = false, controllers_markdown = false;
  auto* controllers = app.add_subcommand("controllers", "List the registered controllers with their parameters (key, unit, "
                                                        "default, range, description).");
  controllers->add_flag("--json", controllers_json, "Print as JSON");
  controllers->add_flag("--markdown", controllers_markdown, "Print as docs/scenario.md's Markdown tables");

  bool schema_json = false, schema_markdown = false;
  auto* schema = app.add_subcommand("schema", "List every scenario key (unit, default, range, meaning) and the cross-field "
                                              "rules, as the loader checks them (src/experiments/schema.cpp declares them).");
  schema->add_flag("--json", schema_json, "Print as JSON (fields with their numeric ranges, and the rules)");
  schema->add_flag("--markdown", schema_markdown, "Print as docs/scenario.md's Markdown table");

  bool presets_json = false;
  auto* presets = app.add_subcommand("presets", "List the vehicle presets (`vehicle: {preset: NAME}`) with their "
                                                "parameters and sources.");
  presets->add_flag("--json", presets_json, "Print as JSON");

  std::vector<std::string> merge_dirs;
  std::string merge_out = "results/sweep";
  auto* merge = app.add_subcommand("merge", "Combine the outputs of sweep shards into the runs.csv and summary.json one "
                                            "unsharded sweep gives.");
  merge->add_option("dirs", merge_dirs, "Shard output directories")->required();
  merge->add_option("--out", merge_out, "Output directory")->capture_default_str();
  bool merge_mat = false;
  std::string merge_mat_version = "5";
  merge->add_flag("--mat", merge_mat, "Also write runs.mat, as sweep --mat does");
  bool merge_figures = false;
  merge->add_flag("--figures", merge_figures, "Also draw the sweep's distribution figures (python3-matplotlib)");
  merge->add_option("--mat-version", merge_mat_version, "MAT-file version: 5 or 7.3")->capture_default_str()
      ->check(CLI::IsMember({"5", "7.3"}));
  bool merge_other_build = false;
  merge->add_flag("--allow-other-build", merge_other_build,
                  "Also merge shards made by another quadtrack build (version or commit) than this one; the merged "
                  "quadtrack.json lists every build (sweep.builds)");

  qt::CampaignOptions camp;
  auto* campaign = app.add_subcommand("campaign", "Run a sweep's shards on a cluster's scheduler.");
  campaign->require_subcommand(1);
  auto* slurm = campaign->add_subcommand(
      "slurm", "Write a Slurm job array of `sweep --shard K/N` and a merge job into DIR (campaign.sbatch, merge.sbatch, the "
               "resolved scenario.yaml every shard reads); with --submit, submit both with sbatch. Run again into the same "
               "DIR to resubmit only the shards whose output is missing or incomplete.");
  add_scenario_options(slurm, camp.scenario, camp.sets, "Scenario YAML file with an uncertainty section");
  slurm->add_option("--shards", camp.shards, "Number of shards N (array tasks)")->required()->check(kWholeNumber)
      ->check(within(qt::integer_in(1, 100000)));
  slurm->add_option("--out", camp.out_dir, "Campaign directory (on a file system the compute nodes share)")->required();
  slurm->add_option("--samples", camp.samples, "Number of samples (lhs, monte_carlo)")->check(kWholeNumber)->check(within(qt::field("uncertainty.samples").range));
  slurm->add_option("--sampling", camp.sampling, "vertices, lhs or monte_carlo");
  slurm->add_option("--seed", camp.seed, "Seed of the sample draw")->check(kWholeNumber)->check(within(qt::field("uncertainty.seed").range));
  slurm->add_option("--partition", camp.partition, "Slurm partition (default: the cluster's)");
  slurm->add_option("--time", camp.time, "Time limit per shard, in Slurm's format (e.g. 30, 1:00:00, 1-00); not 0 (no limit)");
  slurm->add_option("--cpus-per-task", camp.cpus_per_task, "CPUs per shard; each shard runs that many threads")
      ->capture_default_str()->check(kWholeNumber)->check(within(qt::integer_in(1, 256)));
  slurm->add_option("--preamble", camp.preamble, "A file of shell lines (module load, exports) every job runs first; "
                                                 "copied into DIR as preamble-HASH.sh and reused by every re-run; a new one "
                                                 "reaches only what is submitted with it (queued tasks keep theirs)");
  slurm->add_flag("--no-preamble", camp.no_preamble, "Submit without the campaign's preamble from now on (queued tasks keep theirs)");
  slurm->add_flag("--forget-unknown", camp.forget_unknown,
                  "Drop the recorded submissions whose job id sbatch did not print (shown as unknown), once `squeue --me` "
                  "shows they are not queued; the shards are then submitted again");
  slurm->add_option("--account", camp.account, "Passed to sbatch (kept for re-runs)");
  slurm->add_option("--qos", camp.qos, "Passed to sbatch (kept for re-runs)");
  slurm->add_option("--mem", camp.mem, "Memory per shard, in sbatch's form (e.g. 2G); kept for re-runs");
  slurm->add_option("--constraint", camp.constraint, "Node features, passed to sbatch (kept for re-runs)");
  slurm->add_option("--gres", camp.gres, "Generic resources, passed to sbatch (kept for re-runs)");
  slurm->add_flag("--submit", camp.submit, "Check the request with `sbatch --test-only`, then submit the array and the merge "
                                           "(after it) with sbatch, and print their job ids; a re-run submits nothing that is "
                                           "still queued or running. With or without it, squeue is asked where each "
                                           "submitted shard is; a shard it cannot answer for (unreachable controller, "
                                           "no answer within QUADTRACK_SLURM_TIMEOUT_S seconds, default 30, for every "
                                           "Slurm call) is unknown: nothing is submitted for it, and --submit exits 1. "
                                           "A shard killed by its time limit is resubmitted only with another --time");

  qt::FilesOptions files_opts;
  auto* files_cmd = app.add_subcommand(
      "files", "The ownership rule, for tools/safeio.py and the scripts: `check PATH...` (exit 2 unless each may be "
               "written: absent, or a file quadtrack sealed), `check-dir TARGET`, `commit TEMP TARGET` (seal TEMP's mark, "
               "check, rename), `publish STAGING TARGET COMMAND` (list a staging folder in a manifest and swap it in), "
               "`sealed PATH...` (exit 1 at the first that is not sealed).");
  // One list, ACTION first: after "--" every word is positional, so a path that starts with '-' stays a path.
  files_cmd->add_option("words", files_opts.words, "ACTION (check, check-dir, commit, publish, sealed), then its paths")
      ->required();
  files_cmd->add_option("--as", files_opts.as, "The tool or option to name in a refusal (default: quadtrack)");

  std::string export_file, export_out;
  std::vector<std::string> export_sets;
  bool export_horizons = false;
  auto* export_cmd = app.add_subcommand(
      "export", "Write the firmware core's parameter blob for a scenario of the paper's cascade: DIR/qt_params.bin (what "
                "qt_core_init loads, versioned and CRC-32 checked), DIR/qt_params.h (the same as a C array) and "
                "DIR/export.json (docs/EMBEDDED.md).");
  add_scenario_options(export_cmd, export_file, export_sets);
  auto* export_out_opt = export_cmd->add_option("--out", export_out, "Output directory (required unless --print-horizons)");
  export_cmd->add_flag("--print-horizons", export_horizons,
                       "Print the scenario's MPC horizons as 'N2 NU' (a pair the firmware core is built for, else the "
                       "refusal) and write nothing: scripts/pil.sh picks the firmware build by them")
      ->excludes(export_out_opt);

  qt::PilCommandOptions pil_opts;
  auto* pil_cmd = app.add_subcommand(
      "pil", "Fly a scenario processor-in-the-loop: the firmware core on QEMU's mps2-an386 (a Cortex-M4 with FPU), the "
             "plant here, an exchange every control period. Writes DIR/pil.json (status, sizes, painted stack, "
             "soft-double symbols, instructions per update, ISE against the host's double run) beside a run's "
             "trajectory.csv, metrics.json and scenario.yaml. scripts/pil.sh builds the images and calls it.");
  add_scenario_options(pil_cmd, pil_opts.scenario, pil_opts.sets);
  pil_cmd->add_option("--out", pil_opts.out, "Output directory")->required();
  pil_cmd->add_option("--firmware", pil_opts.firmware, "The PIL image (qt_pil_an386.elf)")->required();
  pil_cmd->add_option("--core-image", pil_opts.core_image, "The core image for the STM32F405 (qt_core_f405.elf): sizes and symbols")
      ->required();
  pil_cmd->add_option("--qemu", pil_opts.qemu, "QEMU's Arm system emulator")->capture_default_str();
  pil_cmd->add_option("--hook", pil_opts.hook,
                      "What the image flies: core (qt_core.h, an exchange per control period), crazyflie (the Crazyflie's "
                      "out-of-tree controller hook, a 1 kHz stabilizer tick from tick 1, in its units) or px4 (the PX4 "
                      "module hook, one call per vehicle_angular_velocity sample, in NED/FRD); --core-image is then "
                      "that hook's image (qt_crazyflie_f405.elf, qt_px4_f405.elf) for the sizes")
      ->capture_default_str()->check(CLI::IsMember({"core", "crazyflie", "px4"}));
  pil_cmd->add_option("--cf-output", pil_opts.cf_output,
                      "The Crazyflie hook's output mode: force_torque (controlModeForceTorque: thrust [N] and torques "
                      "[N m]) or force (controlModeForce: per-motor normalised forces from the core's mixer; rotors mode)")
      ->capture_default_str()->check(CLI::IsMember({"force_torque", "force"}));
  pil_cmd->add_option("--px4-rates", pil_opts.px4_rates,
                      "PX4: vehicle_angular_velocity, vehicle_attitude and vehicle_local_position rates [Hz], e.g. "
                      "1000,250,250 (the gyro's a whole multiple of simulation.dt_s's period; the others whole divisors of it)")
      ->capture_default_str();
  pil_cmd->add_option("--px4-jitter-us", pil_opts.px4_jitter_us,
                      "PX4: the largest deviation of a gyro sample's timestamp from its nominal time [us] (uniform, seeded). "
                      "With the gyro at the inner rate an early sample lands in its predecessor's period and the hook "
                      "skips that period: give the gyro a faster rate (--px4-rates 2000,250,250 --set simulation.dt_s=0.0005)")
      ->capture_default_str()->check(CLI::Range(0, 100000));
  pil_cmd->add_option("--timeout", pil_opts.timeout_s, "Longest wait for one reply from the image, and for QEMU to start [s]")
      ->capture_default_str()->check(kRealNumber)->check(within(qt::number_gt(0, 3600)));

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    std::signal(SIGPIPE, SIG_IGN);
    const int code = app.exit(e);  // --help and --version print to stdout: a write error there is an error too
    std::cout.flush();
    if (code == 0 && !std::cout) {
      std::cerr << "error: cannot write to standard output (a full device or a closed pipe)\n";
      return 1;
    }
    return code == 0 ? 0 : 2;
  }
  install_interrupt_handlers();
  const int code = [&]() -> int {
  try {
    if (*run) return cmd_run(file, out, sets, no_log, timing);
    if (*validate) return cmd_validate(file, sets);
    if (*export_cmd) {
      if (export_horizons) return qt::cmd_export_horizons(export_file, export_sets);
      if (export_out.empty()) throw std::invalid_argument("export: --out DIR is required (or --print-horizons)");
      return qt::cmd_export(export_file, export_sets, export_out);
    }
    if (*pil_cmd) return qt::cmd_pil(pil_opts);
    if (*reproduce) return qt::cmd_reproduce(rep);
    if (*tune_cmd) return qt::cmd_tune_baseline(tune);
    if (*gains) return qt::cmd_gains(file, sets, gains_json);
    if (*design) return qt::cmd_design(des);
    if (*l2cmd) return qt::cmd_l2gain(l2);
    if (*compare) return qt::cmd_compare(cmp);
    if (*sweep) return qt::cmd_sweep(sw);
    if (*sensitivity) return qt::cmd_sensitivity(sen);
    if (*view) {
      // "--out=PATH" and "--" before the folders: a path that starts with '-' is a path, never an option.
      std::vector<std::string> args{"--out=" + (view_out.empty() ? (view_dirs.size() == 1 ? view_dirs[0] + "/view.html" : "report.html")
                                                                 : view_out), "--"};
      args.insert(args.end(), view_dirs.begin(), view_dirs.end());
      return qt::cmd_python_page("view.py", args);
    }
    if (*animate) {
      std::vector<std::string> args{"--speed", std::to_string(anim_speed), "--fps", std::to_string(anim_fps),
                                    "--size", anim_size, "--start", std::to_string(anim_start)};
      if (!anim_out.empty()) args.push_back("--out=" + anim_out);
      if (anim_end >= 0) args.insert(args.end(), {"--end", std::to_string(anim_end)});
      args.insert(args.end(), {"--", anim_dir});  // after "--" a path is a path, even one named like an option
      return qt::cmd_python_page("animate.py", args);
    }
    if (*merge) return qt::cmd_merge(merge_dirs, merge_out, merge_mat, merge_mat_version, merge_figures, merge_other_build);
    if (*slurm) return qt::cmd_campaign_slurm(camp);
    if (*files_cmd) return qt::cmd_files(files_opts);
    if (*presets) {
      nlohmann::json all = nlohmann::json::array();
      for (const qt::VehiclePreset& p : qt::vehicle_presets()) {
        const qt::ActuatorParams& a = p.actuator;
        nlohmann::json j = {{"name", p.name}, {"source", p.source},
                            {"vehicle", {{"mass_kg", p.vehicle.mass_kg}, {"arm_length_m", p.vehicle.arm_length_m},
                                         {"gravity_mps2", p.vehicle.gravity_mps2},
                                         {"inertia_kgm2", {p.vehicle.inertia_kgm2.x(), p.vehicle.inertia_kgm2.y(), p.vehicle.inertia_kgm2.z()}}}},
                            {"actuator", {{"layout", a.layout == qt::RotorLayout::table ? "table" : a.layout == qt::RotorLayout::x ? "x" : "plus"},
                                          {"rotor_thrust_min_n", a.rotor_thrust_min_n}, {"rotor_thrust_max_n", a.rotor_thrust_max_n},
                                          {"drag_to_thrust_m", a.drag_to_thrust_m}, {"motor_time_constant_s", a.motor_time_constant_s}}}};
        // The rotor table as the mixer and the plant read it (direction +1: drag torque on the body along
        // +z_B, the rotor spinning clockwise seen from above).
        nlohmann::json rotors = nlohmann::json::array();
        for (const qt::Rotor& r : a.rotor_table(p.vehicle.arm_length_m)) {
          nlohmann::json row = {{"position_m", {r.position_m.x(), r.position_m.y(), r.position_m.z()}},
                                {"direction", r.direction}};
          if (a.speed_model()) {
            row["thrust_coefficient_n_s2"] = r.thrust_coefficient;
            row["moment_coefficient_nm_s2"] = r.moment_coefficient;
          } else {
            row["drag_to_thrust_m"] = r.drag_to_thrust_m;
          }
          rotors.push_back(row);
        }
        j["actuator"]["rotors"] = rotors;
        const qt::AeroParams& ae = p.vehicle.aero;
        j["vehicle"]["aero"] = {{"enabled", ae.enabled},
                                {"parasitic_drag_n_s2_per_m2", {ae.parasitic_drag.x(), ae.parasitic_drag.y(), ae.parasitic_drag.z()}},
                                {"rotor_drag_n_s2_per_m", ae.rotor_drag}, {"induced_inflow_n_s2_per_m", ae.induced_inflow},
                                {"translational_lift_n_s2_per_m2", ae.translational_lift},
                                {"flapping_moment_n_s2", ae.flapping_moment}};
        if (a.speed_model()) {
          j["actuator"]["thrust_coefficient_n_s2"] = a.thrust_coefficient;
          j["actuator"]["moment_coefficient_nm_s2"] = a.moment_coefficient;
          j["actuator"]["rotor_speed_min_radps"] = a.rotor_speed_min_radps;
          j["actuator"]["rotor_speed_max_radps"] = a.rotor_speed_max_radps;
        }
        all.push_back(j);
      }
      if (presets_json) {
        std::cout << all.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
      } else {
        for (const nlohmann::json& j : all)
          std::cout << j["name"].get<std::string>() << ": " << j["vehicle"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << " " << j["actuator"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << "\n  source: "
                    << j["source"].get<std::string>() << "\n";
      }
      return 0;
    }
    if (*schema) {
      if (schema_json) {
        std::cout << qt::schema_json_text();
      } else if (schema_markdown) {
        std::cout << qt::schema_markdown();
      } else {
        for (const qt::Field& f : qt::scenario_fields())
          std::cout << f.key << (f.when.empty() ? "" : " (" + f.when + ")") << " [" << (f.unit.empty() ? "-" : f.unit)
                    << "] default " << f.default_text << ", " << f.range.table() << ": " << f.description << "\n";
      }
      return 0;
    }
    if (*controllers) {
      if (controllers_json) {
        std::cout << qt::controllers_json().dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
      } else if (controllers_markdown) {
        std::cout << qt::controllers_markdown();
      } else {
        for (const qt::ControllerEntry& e : qt::registered_controllers()) {
          std::cout << e.name << ": " << e.description << "\n";
          if (!e.limits.empty()) std::cout << "  (" << e.limits << ")\n";
          for (const qt::ParamInfo& p : e.params)
            std::cout << "  " << p.key << (p.unit.empty() ? "" : " [" + p.unit + "]") << " = " << p.default_text << "  ("
                      << p.range << ") " << p.description << "\n";
        }
      }
      return 0;
    }
  } catch (const qt::ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const qt::OutputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const qt::WriteError& e) {
    std::cerr << "error: " << e.what() << "\n";  // a full disk or an I/O error: the command failed, not the user
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "error: " << e.what() << "\n";  // an I/O failure (disk full, permissions changed)
    return 1;
  } catch (const qt::PilError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  } catch (const qt::Interrupted& e) {
    std::cerr << "quadtrack: " << e.what() << "; nothing was committed (a previous result at the output stays as it was)\n";
    return e.exit_code();
  } catch (const qt::ResourceExhausted& e) {
    std::cerr << "error: " << e.what() << "\n";  // the machine's failure (a thread, memory), not the request's
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory: the command needed more than the machine or its address-space limit "
                 "(ulimit -v) gives; the result it was writing was not committed\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 1;
  }
  return 1;
  }();
  // A full device or a closed pipe on stdout: say so and fail, instead of exiting 0 with the output lost.
  std::cout.flush();
  if (!std::cout) {
    std::cerr << "error: cannot write to standard output (a full device or a closed pipe)\n";
    return code == 0 ? 1 : code;
  }
  return code;
}
