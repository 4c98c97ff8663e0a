// `quadtrack campaign slurm`: a sharded sweep as a Slurm job array plus a merge job that waits for it.
//
// The campaign directory holds the resolved scenario (every shard reads this copy, so editing the
// original during a campaign changes nothing), campaign.sbatch (the array: task K runs
// `quadtrack sweep scenario.yaml --shard K/N`), merge.sbatch (`quadtrack merge` and the figures),
// quadtrack.json (what the campaign is, checked on a re-run) and logs/. With --submit both scripts are
// handed to `sbatch --parsable` as argv arrays (no shell), the merge with --dependency=afterok on the
// array. Re-running into the same directory submits only the shards whose output is missing or
// incomplete (preempted, timed out, interrupted), then the merge again.
//
// The scripts are bash, and every path in them is single-quoted (an apostrophe becomes '\''), so a
// space, an apostrophe or `$(...)` in --out is only a path; no path appears in an #SBATCH line or a
// comment. Slurm's own output goes to /dev/null; each task appends its output to logs/.
#include <filesystem>
#include <iostream>
#include <regex>
#include <sstream>

#include "commands.hpp"
#include "experiments/scenario.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_writer.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

/// A word for bash: single-quoted, with each ' written as '\''.
std::string sh(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

std::string job_name(const std::string& scenario) {
  std::string n = "qt-";
  for (char c : scenario.substr(0, 40))
    n += (std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_') ? c : '_';
  return n;
}

/// Shard K's output is complete: a committed sweep directory of shard K/N that was not interrupted,
/// of this campaign's scenario (its hash), with its runs.csv and summary.json, and every file as the sweep
/// wrote it (a tampered shard, which merge would refuse, is run again).
bool shard_complete(const fs::path& dir, int k, int n, const std::string& scenario_hash) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / "runs.csv", ec) || !fs::is_regular_file(dir / "summary.json", ec)) return false;
  const nlohmann::json m = read_manifest(dir);
  if (m.is_null() || m.value("command", "") != "sweep" || !m.contains("sweep") || !m["sweep"].is_object()) return false;
  const nlohmann::json& id = m["sweep"];
  return id.value("shard", nlohmann::json::array()) == nlohmann::json::array({k, n}) &&
         id.contains("interrupted") && id["interrupted"] == false && id.value("scenario_hash", "") == scenario_hash &&
         tampering(dir).empty();
}

/// "1-4" for all, else "2,5,7".
std::string array_spec(const std::vector<int>& ks, int n) {
  if (static_cast<int>(ks.size()) == n) return "1-" + std::to_string(n);
  std::string s;
  for (int k : ks) {
    if (!s.empty()) s += ',';
    s += std::to_string(k);
  }
  return s;
}

/// The directives and the start of the body both scripts share: the job's name, the site's options, and
/// `setup` (lines run before the output is redirected), and the output into `log` (a shell word relative to
/// $campaign) with a first line naming the job.
std::string preamble(const std::string& name, const CampaignOptions& o, const fs::path& dir, const std::string& setup,
                     const std::string& log, const std::string& what) {
  std::ostringstream h;
  h << "#SBATCH --job-name=" << name << "\n";
  if (!o.partition.empty()) h << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) h << "#SBATCH --time=" << o.time << "\n";
  h << "#SBATCH --output=/dev/null\n"  // each job writes its own log under logs/
    << "set -euo pipefail\n"
    << "campaign=" << sh(dir.string()) << "\n"
    << setup
    << "exec >>\"$campaign/logs/" << log << "\" 2>&1\n"
    << "echo \"" << what << " on $(hostname) at $(date -u +%FT%TZ), job ${SLURM_JOB_ID:-?}\"\n";
  return h.str();
}

std::string shard_script(const std::string& name, const CampaignOptions& o, const fs::path& dir, const fs::path& bin) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# One shard of a quadtrack sweep per array task; written by `quadtrack campaign slurm`.\n"
    << "# Submit from the campaign directory's parent or anywhere: sbatch campaign.sbatch (all shards),\n"
    << "# or sbatch --array=K,... campaign.sbatch for some of them.\n"
    << "#SBATCH --array=1-" << o.shards << "\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
    << preamble(name, o, dir, "k=\"$SLURM_ARRAY_TASK_ID\"\n", "shard_$k.log", "shard $k/" + std::to_string(o.shards))
    << "exec " << sh(bin.string()) << " sweep \"$campaign/scenario.yaml\" --shard \"$k/" << o.shards
    << "\" --threads \"${SLURM_CPUS_PER_TASK:-1}\" --out \"$campaign/shard_$k\" --no-figures\n";
  return s.str();
}

std::string merge_script(const std::string& name, const CampaignOptions& o, const fs::path& dir, const fs::path& bin) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# Merges the shards of the campaign into merged/ and draws its figures; written by\n"
    << "# `quadtrack campaign slurm`. Submit it after the array: sbatch --dependency=afterok:ARRAY_ID merge.sbatch\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n"
    << preamble(name + "-merge", o, dir, "", "merge.log", "merge")
    << "shards=()\n"
    << "for k in $(seq 1 " << o.shards << "); do shards+=(\"$campaign/shard_$k\"); done\n"
    << "exec " << sh(bin.string()) << " merge \"${shards[@]}\" --out \"$campaign/merged\" --figures\n";
  return s.str();
}

/// The job id `sbatch --parsable` printed ("ID" or "ID;CLUSTER").
std::string submit(const std::vector<std::string>& argv) {
  std::string out;
  const int rc = run_process(argv, {.output = &out});
  if (rc == 127) throw std::runtime_error("campaign: sbatch was not found on PATH (is this a Slurm login node?)");
  const std::smatch m = [&] {
    std::smatch r;
    static const std::regex id("^\\s*([0-9]+)(;[^\\s]*)?\\s*$");
    std::regex_match(out, r, id);
    return r;
  }();
  if (rc != 0 || m.empty()) {
    std::string cmd;
    for (const std::string& a : argv) {
      if (!cmd.empty()) cmd += ' ';
      cmd += sh(a);
    }
    throw std::runtime_error("campaign: `" + cmd + "` failed (exit " + std::to_string(rc) + "): " + out);
  }
  return m[1].str();
}

}  // namespace

int cmd_campaign_slurm(const CampaignOptions& o) {
  static const std::regex partition("^[A-Za-z0-9._,-]{1,64}$"), time("^([0-9]{1,6}([-:][0-9]{1,2}){0,3}|UNLIMITED|INFINITE)$");
  if (o.shards < 1 || o.shards > 100000)
    throw std::invalid_argument("--shards " + std::to_string(o.shards) + ": expected a whole number in [1, 100000]");
  if (!o.partition.empty() && !std::regex_match(o.partition, partition))
    throw std::invalid_argument("--partition " + o.partition + ": expected a Slurm partition name (letters, digits, . _ , -)");
  if (!o.time.empty() && !std::regex_match(o.time, time))
    throw std::invalid_argument("--time " + o.time + ": expected a Slurm time (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM:SS)");
  if (o.cpus_per_task < 1 || o.cpus_per_task > 256)
    throw std::invalid_argument("--cpus-per-task " + std::to_string(o.cpus_per_task) + ": expected a whole number in [1, 256]");
  if (o.out_dir.empty()) throw std::invalid_argument("--out: the campaign directory is required");

  const Scenario s = load_sweep_scenario(o.scenario, o.sets, o.samples, o.sampling, o.seed);
  const std::string yaml = scenario_to_yaml(s);
  const std::string hash = fnv1a64_hex(yaml);
  const fs::path dir = fs::absolute(o.out_dir).lexically_normal();
  const fs::path bin = fs::canonical("/proc/self/exe");
  const std::string name = job_name(s.name);
  const nlohmann::json identity = {{"scenario", s.name},  {"scenario_hash", hash}, {"shards", o.shards},
                                   {"partition", o.partition}, {"time", o.time}, {"cpus_per_task", o.cpus_per_task}};

  const nlohmann::json existing = read_manifest(dir);
  const bool resume = !existing.is_null() && existing.value("command", "") == "campaign";
  if (resume) {
    const nlohmann::json& was = existing.value("campaign", nlohmann::json::object());
    for (const char* field : {"scenario_hash", "shards"})
      if (was.value(field, nlohmann::json()) != identity[field])
        throw OutputError("campaign: " + o.out_dir + " holds a campaign with another " + field + " (" +
                          was.value(field, nlohmann::json()).dump() + ", now " + identity[field].dump() +
                          "); choose a new --out for a new campaign");
    // Same scenario and shards: the scripts are rewritten (partition, time and CPUs may change), and the
    // shards' copy of the scenario restored if it was deleted; one edited by hand is refused.
    const fs::path copy = dir / "scenario.yaml";
    if (!fs::exists(copy)) write_file_atomic(copy, yaml);
    else if (fnv1a64_hex(read_file(copy)) != hash)
      throw OutputError("campaign: " + copy.string() + " was edited since the campaign began (its shards would not " +
                        "be slices of one campaign); restore it or choose a new --out");
    write_file_atomic(dir / "campaign.sbatch", shard_script(name, o, dir, bin));
    write_file_atomic(dir / "merge.sbatch", merge_script(name, o, dir, bin));
    fs::create_directories(dir / "logs");
  } else {
    AtomicDirectory out(dir, "campaign", {o.scenario});  // refuses a directory that is not ours before writing anything
    write_file_atomic(out.staging() / "scenario.yaml", yaml);
    write_file_atomic(out.staging() / "campaign.sbatch", shard_script(name, o, dir, bin));
    write_file_atomic(out.staging() / "merge.sbatch", merge_script(name, o, dir, bin));
    fs::create_directories(out.staging() / "logs");
    out.manifest()["scenario"] = s.name;
    out.manifest()["scenario_hash"] = hash;
    out.manifest()["campaign"] = identity;
    out.commit();
  }
  for (const char* f : {"campaign.sbatch", "merge.sbatch"})
    fs::permissions(dir / f, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);

  std::vector<int> todo;
  for (int k = 1; k <= o.shards; ++k) {
    const fs::path shard = dir / ("shard_" + std::to_string(k));
    if (shard_complete(shard, k, o.shards, hash)) continue;
    todo.push_back(k);
    // A shard whose files changed after the sweep wrote them would be refused by merge and, being no
    // longer quadtrack's, by the resubmitted sweep too: it is moved aside (kept, never deleted) first.
    std::error_code ec;
    if (!read_manifest(shard).is_null() && !tampering(shard).empty()) {
      const std::string why = tampering(shard);
      fs::path aside;
      for (int i = 1; i < 1000 && (aside.empty() || fs::symlink_status(aside, ec).type() != fs::file_type::not_found); ++i)
        aside = dir / ("shard_" + std::to_string(k) + ".refused-" + std::to_string(i));
      fs::rename(shard, aside);
      std::cout << "  shard " << k << ": " << why << "; moved to " << aside.filename().string() << " and to be run again\n";
    }
  }
  std::cout << "campaign " << s.name << ": " << o.shards << " shards in " << o.out_dir << " ("
            << (resume ? "existing" : "new") << "): scenario.yaml, campaign.sbatch, merge.sbatch\n"
            << "  shards to run: " << (todo.empty() ? std::string("none") : array_spec(todo, o.shards)) << "\n";
  if (!o.submit) {
    std::cout << "  submit with --submit, or by hand:\n"
              << "    sbatch --parsable --array=" << (todo.empty() ? "1-" + std::to_string(o.shards) : array_spec(todo, o.shards))
              << " " << sh((dir / "campaign.sbatch").string()) << "\n"
              << "    sbatch --dependency=afterok:ARRAY_ID " << sh((dir / "merge.sbatch").string()) << "\n";
    return 0;
  }
  std::string array_id;
  if (!todo.empty())
    array_id = submit({"sbatch", "--parsable", "--array=" + array_spec(todo, o.shards), (dir / "campaign.sbatch").string()});
  std::vector<std::string> merge_argv{"sbatch", "--parsable"};
  if (!array_id.empty()) merge_argv.push_back("--dependency=afterok:" + array_id);
  merge_argv.push_back((dir / "merge.sbatch").string());
  const std::string merge_id = submit(merge_argv);
  const std::string ids = array_id.empty() ? merge_id : array_id + "," + merge_id;
  if (!array_id.empty()) std::cout << "  submitted shards " << array_spec(todo, o.shards) << " as job array " << array_id << "\n";
  std::cout << "  submitted the merge as job " << merge_id << (array_id.empty() ? "" : " (after the array succeeds)") << "\n"
            << "  watch:   squeue -j " << ids << "\n"
            << "  history: sacct -j " << ids << " (where the cluster keeps accounting)\n"
            << "  logs:    " << sh((dir / "logs").string()) << "; results: " << sh((dir / "merged").string()) << "\n"
            << "  if a shard fails or is preempted, run this command again: it resubmits only the missing shards\n";
  return 0;
}

}  // namespace quadtrack
