// `quadtrack sweep` and `quadtrack merge`: uncertainty campaigns, sharded across machines if wanted.
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <exception>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "io/mat_file.hpp"
#include "commands.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
#include "io/campaign_files.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_interrupt(int) { g_stop.store(true); }

std::pair<int, int> parse_shard(const std::string& s) {
  const auto slash = s.find('/');
  const std::optional<long> k = slash == std::string::npos ? std::nullopt : parse_whole_number(s.substr(0, slash));
  const std::optional<long> n = slash == std::string::npos ? std::nullopt : parse_whole_number(s.substr(slash + 1));
  if (!k || !n || *k < 1 || *n > 1000000 || *k > *n)
    throw std::invalid_argument("--shard " + s + ": expected K/N, two whole numbers with 1 <= K <= N, e.g. 3/16");
  return {static_cast<int>(*k - 1), static_cast<int>(*n)};
}

/// What a sweep's quadtrack.json records of the campaign it is a slice of (merge checks it).
nlohmann::json sweep_identity(const Scenario& s, const UncertaintySet& u, std::size_t samples, int shard, int shards) {
  nlohmann::json ranges = nlohmann::json::array();
  for (const auto& [lo, hi] : u.ranges) ranges.push_back({lo, hi});
  return {{"scenario_hash", fnv1a64_hex(scenario_to_yaml(s))},
          {"seed", u.seed},
          {"sampling", to_string(u.sampling)},
          {"samples", samples},
          {"parameters", u.names},
          {"ranges", ranges},
          {"shard", {shard + 1, shards}}};
}

}  // namespace

Scenario load_sweep_scenario(const std::string& file, const std::vector<std::string>& sets, int samples,
                             const std::string& sampling, long seed) {
  Scenario s = load_scenario(file, sets);
  UncertaintySet& u = s.uncertainty;
  if (u.empty())
    throw std::invalid_argument(file + ": no uncertainty section; add e.g. `uncertainty: {parameters: {mass: [0.6, 1.4]}, "
                                "sampling: lhs, samples: 100, seed: 1}`");
  if (samples > 0) u.samples = samples;
  if (!sampling.empty()) {
    if (sampling == "vertices") u.sampling = Sampling::vertices;
    else if (sampling == "lhs") u.sampling = Sampling::lhs;
    else if (sampling == "monte_carlo") u.sampling = Sampling::monte_carlo;
    else throw std::invalid_argument("--sampling " + sampling + ": expected vertices, lhs or monte_carlo");
  }
  if (seed >= 0) u.seed = static_cast<unsigned long>(seed);
  return s;
}

int cmd_sweep(const SweepOptions& o) {
  Scenario s = load_sweep_scenario(o.scenario, o.sets, o.samples, o.sampling, o.seed);
  UncertaintySet& u = s.uncertainty;
  const auto [shard, shards] = parse_shard(o.shard);
  const std::vector<UncertaintySample> samples = draw_samples(u);
  AtomicDirectory out(o.out_dir, "sweep");  // refuses a directory that is not ours before any run
  out.manifest()["scenario"] = s.name;
  out.manifest()["sweep"] = sweep_identity(s, u, samples.size(), shard, shards);
  int mine = 0;
  for (const UncertaintySample& x : samples) mine += x.index % shards == shard;

  g_stop.store(false);
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
  std::atomic<int> progress{0};
  std::vector<SweepRow> rows;
  std::exception_ptr error;
  std::atomic<bool> finished{false};
  std::thread work([&] {
    try {
      rows = run_sweep(s, u, samples, o.threads, shard, shards, g_stop, progress);
    } catch (...) {
      error = std::current_exception();
    }
    finished.store(true);
  });
  const bool tty = ::isatty(STDERR_FILENO) && !std::getenv("CI");
  while (!finished.load() && progress.load() < mine && !g_stop.load()) {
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
  if (error) std::rethrow_exception(error);
  const bool interrupted = static_cast<int>(rows.size()) < mine;

  const SweepSummary sum = summarise(rows);
  out.manifest()["sweep"]["interrupted"] = interrupted;
  write_file_atomic(out.staging() / "runs.csv", runs_csv(u, rows));
  write_file_atomic(out.staging() / "summary.json", summary_json(sum, rows, interrupted));
  write_file_atomic(out.staging() / "sweep.yaml", scenario_to_yaml(s));
  if (o.mat)
    write_mat_file(out.staging() / "runs.mat", parse_mat_version(o.mat_version), "runs", csv_columns(runs_csv(u, rows)),
                   "summary", nlohmann::json::parse(summary_json(sum, rows, interrupted)), "sweep", scenario_to_yaml(s));
  if (!o.no_figures && !rows.empty() && shards == 1) {
    // The worst run (largest position ISE among ok runs, or the first failure) flown again with its record.
    const SweepRow* worst = &rows.front();
    for (const SweepRow& r : rows) {
      const double a = r.ise[0] + r.ise[1] + r.ise[2], b = worst->ise[0] + worst->ise[1] + worst->ise[2];
      if ((r.status != ExitCode::ok && worst->status == ExitCode::ok) || (r.status == worst->status && a > b)) worst = &r;
    }
    const RunOutput wr = run_scenario(apply_sample(s, u, UncertaintySample{worst->index, worst->factors}), Record::log_rate);
    fs::create_directories(out.staging() / "worst_run");
    write_run_files(out.staging() / "worst_run", wr);
    const bool drawn =
        run_python_tool(o.tools_dir + "/plot_sweep.py", {out.staging().string()}) &&
        run_python_tool(o.tools_dir + "/plot_run.py",
                        {"--out", (out.staging() / "figures").string(), "--prefix", "worst_run",
                         "worst run (sample " + std::to_string(worst->index) + ")=" +
                             (out.staging() / "worst_run" / "trajectory.csv").string()});
    if (!drawn) std::cerr << "warning: sweep figures not drawn (needs python3-matplotlib)\n";
  }
  out.commit();
  std::cout << s.name << ": " << rows.size() << "/" << mine << " runs" << (shards > 1 ? " (shard " + o.shard + ")" : "")
            << (interrupted ? ", interrupted" : "") << ", " << sum.failures << " diverged, " << sum.invalid_configs
            << " invalid samples; wrote " << o.out_dir
            << "/{runs.csv,summary.json,sweep.yaml" << (o.mat ? ",runs.mat}\n" : "}\n");
  return interrupted ? 130 : 0;
}

int cmd_merge(const std::vector<std::string>& dirs, const std::string& out_dir, bool mat, const std::string& mat_version,
              bool figures) {
  AtomicDirectory out(out_dir, "merge");  // refuses a directory that is not ours before reading anything
  std::vector<std::string> names;
  std::vector<SweepRow> all;
  nlohmann::json first;  // the first shard's identity, which every other must match
  std::string first_dir;
  std::vector<std::string> seen;  // seen[K-1]: the directory of shard K
  for (const std::string& d : dirs) {
    auto refuse = [&](const std::string& why) { throw std::invalid_argument("merge: " + d + ": " + why); };
    for (const char* f : {"runs.csv", "summary.json"})
      if (!fs::exists(fs::path(d) / f)) refuse(std::string("has no ") + f + " (not a sweep output)");
    const nlohmann::json m = read_manifest(d);
    if (m.is_null() || m.value("command", "") != "sweep" || !m.contains("sweep") || !m["sweep"].is_object())
      refuse("has no quadtrack.json of a sweep: it cannot be checked to belong to this campaign");
    nlohmann::json id = m["sweep"];
    id["version"] = m["quadtrack"];
    const auto shard = id.value("shard", nlohmann::json::array());
    if (!shard.is_array() || shard.size() != 2 || !shard[0].is_number_integer() || !shard[1].is_number_integer() ||
        shard[0].get<long>() < 1 || shard[0].get<long>() > shard[1].get<long>())
      refuse("quadtrack.json: sweep.shard is not [K, N] with 1 <= K <= N");
    if (id.value("interrupted", false))
      refuse("shard " + shard[0].dump() + "/" + shard[1].dump() + " was interrupted; run it again before merging");
    const long k = shard[0].get<long>(), n = shard[1].get<long>();
    if (first.is_null()) {
      first = id;
      first_dir = d;
      seen.assign(static_cast<std::size_t>(n), "");
    } else {
      for (const char* field : {"version", "seed", "sampling", "samples", "parameters", "ranges", "scenario_hash"})
        if (id[field] != first[field])
          refuse("its " + std::string(field) + " (" + id[field].dump() + ") differs from " + first_dir + "'s (" +
                 first[field].dump() + "): the shards are not slices of one campaign");
      if (n != first["shard"][1].get<long>())
        refuse("it is a shard of " + std::to_string(n) + ", " + first_dir + " one of " + first["shard"][1].dump());
    }
    std::string& slot = seen[static_cast<std::size_t>(k - 1)];
    if (!slot.empty()) refuse("shard " + std::to_string(k) + "/" + std::to_string(n) + " is also " + slot);
    slot = d;
    std::vector<std::string> shard_names;
    const std::vector<SweepRow> rows = parse_runs_csv(read_file(fs::path(d) / "runs.csv"), shard_names, d + "/runs.csv");
    if (shard_names != id["parameters"].get<std::vector<std::string>>())
      refuse("runs.csv's parameter columns differ from its quadtrack.json");
    // Exactly the samples this shard owns: index % N == K - 1, every one of them, each once.
    const long samples = id["samples"].get<long>();
    const long expected = samples / n + (samples % n > k - 1 ? 1 : 0);
    for (const SweepRow& r : rows)
      if (r.index >= samples || r.index % n != k - 1)
        refuse("runs.csv has sample " + std::to_string(r.index) + ", which is not shard " + std::to_string(k) + "/" +
               std::to_string(n) + "'s");
    if (static_cast<long>(rows.size()) != expected)
      refuse("runs.csv has " + std::to_string(rows.size()) + " runs; shard " + std::to_string(k) + "/" +
             std::to_string(n) + " of " + std::to_string(samples) + " samples has " + std::to_string(expected));
    names = shard_names;
    all.insert(all.end(), rows.begin(), rows.end());
  }
  for (std::size_t k = 0; k < seen.size(); ++k)
    if (seen[k].empty())
      throw std::invalid_argument("merge: shard " + std::to_string(k + 1) + "/" + std::to_string(seen.size()) +
                                  " is missing; the merged summary would look complete without it");
  std::sort(all.begin(), all.end(), [](const SweepRow& a, const SweepRow& b) { return a.index < b.index; });
  for (std::size_t i = 1; i < all.size(); ++i)
    if (all[i].index == all[i - 1].index)
      throw std::invalid_argument("merge: sample " + std::to_string(all[i].index) + " appears in two shards");
  UncertaintySet u;
  u.names = names;
  write_file_atomic(out.staging() / "runs.csv", runs_csv(u, all));
  write_file_atomic(out.staging() / "summary.json", summary_json(summarise(all), all, false));
  if (fs::exists(fs::path(first_dir) / "sweep.yaml"))
    copy_file_atomic(fs::path(first_dir) / "sweep.yaml", out.staging() / "sweep.yaml");
  if (mat) {
    const fs::path yaml = fs::path(first_dir) / "sweep.yaml";
    write_mat_file(out.staging() / "runs.mat", parse_mat_version(mat_version), "runs", csv_columns(runs_csv(u, all)),
                   "summary", nlohmann::json::parse(summary_json(summarise(all), all, false)), "sweep",
                   fs::exists(yaml) ? read_file(yaml) : std::string());
  }
  if (figures && !run_python_tool(data_path("tools") + "/plot_sweep.py", {out.staging().string()}))
    std::cerr << "warning: merge figures not drawn (needs python3-matplotlib)\n";
  nlohmann::json merged = first;
  merged.erase("version");
  merged["shard"] = {1, 1};
  merged["merged_from"] = dirs;
  out.manifest()["sweep"] = merged;
  out.commit();
  std::cout << "merged " << dirs.size() << " shards, " << all.size() << " runs into " << out_dir << "\n";
  return 0;
}

}  // namespace quadtrack
