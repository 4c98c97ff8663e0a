// `quadtrack sweep` and `quadtrack merge`: uncertainty campaigns, sharded across machines if wanted.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "commands.hpp"
#include "io/outputs.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
#include "io/sweep.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_interrupt(int) { g_stop.store(true); }

std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  int k = 0, n = 0;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    k = std::stoi(s.substr(0, slash));
    n = std::stoi(s.substr(slash + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard " + s + ": expected K/N with 1 <= K <= N, e.g. 3/16");
  }
  if (n < 1 || k < 1 || k > n) throw std::invalid_argument("--shard " + s + ": expected K/N with 1 <= K <= N");
  return {k - 1, n};
}

}  // namespace

int cmd_sweep(const SweepOptions& o) {
  Scenario s = load_scenario(o.scenario, o.sets);
  UncertaintySet& u = s.uncertainty;
  if (u.empty())
    throw std::invalid_argument(o.scenario + ": no uncertainty section; add e.g. `uncertainty: {parameters: {mass: [0.6, 1.4]}, "
                                "sampling: lhs, samples: 100, seed: 1}`");
  if (o.samples > 0) u.samples = o.samples;
  if (!o.sampling.empty()) {
    if (o.sampling == "vertices") u.sampling = Sampling::vertices;
    else if (o.sampling == "lhs") u.sampling = Sampling::lhs;
    else if (o.sampling == "monte_carlo") u.sampling = Sampling::monte_carlo;
    else throw std::invalid_argument("--sampling " + o.sampling + ": expected vertices, lhs or monte_carlo");
  }
  if (o.seed >= 0) u.seed = static_cast<unsigned long>(o.seed);
  const auto [shard, shards] = parse_shard(o.shard);
  const std::vector<UncertaintySample> samples = draw_samples(u);
  int mine = 0;
  for (const UncertaintySample& x : samples) mine += x.index % shards == shard;

  g_stop.store(false);
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  std::atomic<int> progress{0};
  std::vector<SweepRow> rows;
  std::thread work([&] { rows = run_sweep(s, u, samples, o.threads, shard, shards, g_stop, progress); });
  const bool tty = ::isatty(STDERR_FILENO) && !std::getenv("CI");
  while (progress.load() < mine && !g_stop.load()) {
    if (tty) {
      const int k = progress.load(), width = 40, filled = mine ? width * k / mine : width;
      std::cerr << "\r[" << std::string(filled, '#') << std::string(width - filled, '.') << "] " << k << "/" << mine << std::flush;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  work.join();
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (tty) std::cerr << "\r" << std::string(60, ' ') << "\r";
  const bool interrupted = static_cast<int>(rows.size()) < mine;

  const SweepSummary sum = summarise(rows);
  AtomicDirectory out(o.out_dir);
  write_file_atomic(out.staging() / "runs.csv", runs_csv(u, rows));
  write_file_atomic(out.staging() / "summary.json", summary_json(sum, rows, interrupted));
  write_file_atomic(out.staging() / "sweep.yaml", scenario_to_yaml(s));
  if (!o.no_figures && !rows.empty() && shards == 1) {
    // The worst run (largest position ISE among ok runs, or the first failure) flown again with its record.
    const SweepRow* worst = &rows.front();
    for (const SweepRow& r : rows) {
      const double a = r.ise[0] + r.ise[1] + r.ise[2], b = worst->ise[0] + worst->ise[1] + worst->ise[2];
      if ((r.status != ExitCode::ok && worst->status == ExitCode::ok) || (r.status == worst->status && a > b)) worst = &r;
    }
    const RunOutput wr = run_scenario(apply_sample(s, u, UncertaintySample{worst->index, worst->factors}));
    fs::create_directories(out.staging() / "worst_run");
    write_run_files(out.staging() / "worst_run", wr);
    const std::string py = std::getenv("QUADTRACK_PYTHON") ? std::getenv("QUADTRACK_PYTHON") : "/usr/bin/python3";
    const std::string cmd = "'" + py + "' '" + o.tools_dir + "/plot_sweep.py' '" + out.staging().string() + "' && '" + py +
                            "' '" + o.tools_dir + "/plot_run.py' --out '" + (out.staging() / "figures").string() +
                            "' --prefix worst_run 'worst run (sample " + std::to_string(worst->index) + ")=" +
                            (out.staging() / "worst_run" / "trajectory.csv").string() + "'";
    if (std::system(cmd.c_str()) != 0) std::cerr << "warning: sweep figures not drawn (needs python3-matplotlib)\n";
  }
  out.commit();
  std::cout << s.name << ": " << rows.size() << "/" << mine << " runs" << (shards > 1 ? " (shard " + o.shard + ")" : "")
            << (interrupted ? ", interrupted" : "") << ", " << sum.failures << " not ok; wrote " << o.out_dir
            << "/{runs.csv,summary.json,sweep.yaml}\n";
  return interrupted ? 130 : 0;
}

int cmd_merge(const std::vector<std::string>& dirs, const std::string& out_dir) {
  std::vector<std::string> names;
  std::vector<SweepRow> all;
  bool interrupted = false;
  for (const std::string& d : dirs) {
    for (const char* f : {"runs.csv", "summary.json"})
      if (!fs::exists(fs::path(d) / f)) throw std::invalid_argument("merge: " + d + " has no " + f + " (not a sweep output)");
    std::vector<std::string> n;
    const std::vector<SweepRow> rows = parse_runs_csv(read_file(fs::path(d) / "runs.csv"), n, d + "/runs.csv");
    if (!names.empty() && n != names) throw std::invalid_argument(d + "/runs.csv: different parameters from the first shard");
    names = n;
    all.insert(all.end(), rows.begin(), rows.end());
    interrupted |= read_file(fs::path(d) / "summary.json").find("\"interrupted\": true") != std::string::npos;
  }
  std::sort(all.begin(), all.end(), [](const SweepRow& a, const SweepRow& b) { return a.index < b.index; });
  for (std::size_t i = 1; i < all.size(); ++i)
    if (all[i].index == all[i - 1].index)
      throw std::invalid_argument("merge: sample " + std::to_string(all[i].index) + " appears in two shards");
  UncertaintySet u;
  u.names = names;
  AtomicDirectory out(out_dir);
  write_file_atomic(out.staging() / "runs.csv", runs_csv(u, all));
  write_file_atomic(out.staging() / "summary.json", summary_json(summarise(all), all, interrupted));
  if (fs::exists(fs::path(dirs.front()) / "sweep.yaml")) copy_file_atomic(fs::path(dirs.front()) / "sweep.yaml", out.staging() / "sweep.yaml");
  out.commit();
  std::cout << "merged " << dirs.size() << " shards, " << all.size() << " runs into " << out_dir << "\n";
  return 0;
}

}  // namespace quadtrack
