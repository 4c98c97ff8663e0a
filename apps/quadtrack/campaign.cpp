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
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <regex>
#include <sstream>

#include "commands.hpp"
#include "experiments/campaign.hpp"
#include "experiments/scenario.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_writer.hpp"

namespace quadtrack {

namespace fs = std::filesystem;

namespace {

std::string hash_of_file(const fs::path& p) {
  try {
    return fnv1a64_hex(read_file(p));
  } catch (const std::exception&) {
    return "";
  }
}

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
/// `setup` (lines run before the output is redirected), the site's preamble (DIR/preamble.sh, if any), and
/// the output into `log` (a shell word relative to $campaign) with a first line naming the job. Slurm's own
/// output (a time limit, an out-of-memory kill) goes to logs/slurm-%A_%a.out, set on sbatch's command line
/// (a path never appears in an #SBATCH line).
std::string preamble(const std::string& name, const CampaignOptions& o, const fs::path& dir, const std::string& setup,
                     const std::string& log, const std::string& what) {
  std::ostringstream h;
  h << "#SBATCH --job-name=" << name << "\n";
  if (!o.partition.empty()) h << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time.empty()) h << "#SBATCH --time=" << o.time << "\n";
  h << "set -euo pipefail\n"
    << "campaign=" << sh(dir.string()) << "\n"
    << setup
    << "exec >>\"$campaign/logs/" << log << "\" 2>&1\n"
    << "echo \"" << what << " on $(hostname) at $(date -u +%FT%TZ), job ${SLURM_JOB_ID:-?}\"\n"
    << "if [ -f \"$campaign/preamble.sh\" ]; then source \"$campaign/preamble.sh\"; fi  # the site's lines (--preamble)\n";
  return h.str();
}

std::string shard_script(const std::string& name, const CampaignOptions& o, const fs::path& dir, const fs::path& bin) {
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# One shard of a quadtrack sweep per array task; written by `quadtrack campaign slurm`.\n"
    << "# Submit with the command `quadtrack campaign slurm` prints (it sets the array and the logs).\n"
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
    << "# `quadtrack campaign slurm`, which submits it after the array (--dependency=afterok, --kill-on-invalid-dep).\n"
    << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=1\n"
    << preamble(name + "-merge", o, dir, "", "merge.log", "merge")
    << "shards=()\n"
    << "for k in $(seq 1 " << o.shards << "); do shards+=(\"$campaign/shard_$k\"); done\n"
    << "exec " << sh(bin.string()) << " merge \"${shards[@]}\" --out \"$campaign/merged\" --figures\n";
  return s.str();
}

/// A scheduler's refusal (a bad partition, a time over the limit, an array over MaxArraySize): the user's
/// request to change, exit 2, with Slurm's own message.
class SchedulerError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

std::string joined(const std::vector<std::string>& argv) {
  std::string cmd;
  for (const std::string& a : argv) {
    if (!cmd.empty()) cmd += ' ';
    cmd += sh(a);
  }
  return cmd;
}

/// Runs a Slurm client; its output, or SchedulerError with Slurm's message when it fails.
std::string slurm(const std::vector<std::string>& argv) {
  std::string out;
  const int rc = run_process(argv, {.output = &out});
  if (rc == 127) throw SchedulerError("campaign: " + argv[0] + " was not found on PATH (is this a Slurm login node?)");
  if (rc != 0) {
    while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
    throw SchedulerError("campaign: `" + joined(argv) + "` failed (exit " + std::to_string(rc) + "): " + out);
  }
  return out;
}

/// The job id `sbatch --parsable` printed ("ID" or "ID;CLUSTER").
std::string submit(const std::vector<std::string>& argv) {
  const std::string out = slurm(argv);
  std::smatch m;
  static const std::regex id("^\\s*([0-9]+)(;[^\\s]*)?\\s*$");
  if (!std::regex_match(out, m, id)) throw SchedulerError("campaign: `" + joined(argv) + "` printed no job id: " + out);
  return m[1].str();
}

/// What Slurm says of a job or array task: its state, or "" when it has left the queue.
struct QueueState {
  std::string state, reason;
};

/// The queued and running tasks of the given jobs, by "ID" or "ID_TASK" (squeue -r lists each task).
std::map<std::string, QueueState> queue_of(const std::vector<std::string>& ids) {
  std::map<std::string, QueueState> q;
  if (ids.empty()) return q;
  std::string list;
  for (const std::string& i : ids) list += (list.empty() ? "" : ",") + i;
  std::string out;
  // A job that has left the queue makes squeue fail with "Invalid job id": then ask per job.
  const int rc = run_process({"squeue", "-h", "-r", "-j", list, "-o", "%i|%T|%r"}, {.output = &out});
  if (rc != 0 && ids.size() > 1) {
    for (const std::string& i : ids)
      for (auto& [k, v] : queue_of({i})) q[k] = v;
    return q;
  }
  if (rc != 0) return q;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    const auto a = line.find('|'), b = line.rfind('|');
    if (a == std::string::npos || a == b) continue;
    q[line.substr(0, a)] = {line.substr(a + 1, b - a - 1), line.substr(b + 1)};
  }
  return q;
}

/// sacct's final state of a job or task ("FAILED", "TIMEOUT", "OUT_OF_MEMORY", ...), "" without accounting.
std::string accounting_state(const std::string& id) {
  std::string out;
  if (run_process({"sacct", "-n", "-X", "-P", "-j", id, "-o", "JobID,State"}, {.output = &out}) != 0) return "";
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    const auto bar = line.find('|');
    if (bar != std::string::npos && line.substr(0, bar) == id) return line.substr(bar + 1);
  }
  return "";
}

/// The last line of Slurm's own log of a task that says why it ended (slurmstepd's "error:" or
/// "CANCELLED"), or "".
std::string slurm_log_reason(const fs::path& log) {
  std::ifstream f(log);
  std::string line, last;
  while (std::getline(f, line))
    if (line.find("error") != std::string::npos || line.find("CANCELLED") != std::string::npos ||
        line.find("oom") != std::string::npos || line.find("Killed") != std::string::npos)
      last = line;
  return last;
}

/// A Slurm time limit in minutes (rounded up), or nullopt if `t` is not one of Slurm's forms: M, M:S,
/// H:M:S, D-H, D-H:M, D-H:M:S, or UNLIMITED/INFINITE (then +inf).
std::optional<double> slurm_minutes(const std::string& t) {
  if (t == "UNLIMITED" || t == "INFINITE") return std::numeric_limits<double>::infinity();
  static const std::regex forms("^(?:([0-9]{1,5})-([0-9]{1,2})(?::([0-9]{1,2})(?::([0-9]{1,2}))?)?|([0-9]{1,7})(?::([0-9]{1,2})(?::([0-9]{1,2}))?)?)$");
  std::smatch m;
  if (!std::regex_match(t, m, forms)) return std::nullopt;
  auto n = [&](int i) { return m[i].matched ? std::stod(m[i].str()) : 0.0; };
  if (m[1].matched) return n(1) * 1440 + n(2) * 60 + n(3) + std::ceil(n(4) / 60);  // D-H[:M[:S]]
  if (m[7].matched) return n(5) * 60 + n(6) + std::ceil(n(7) / 60);                 // H:M:S
  return n(5) + std::ceil(n(6) / 60);                                               // M[:S]
}

/// `%` starts a Slurm file-name pattern: a campaign path with one cannot name its logs.
void refuse_percent(const fs::path& dir) {
  if (dir.string().find('%') != std::string::npos)
    throw std::invalid_argument("--out " + dir.string() + ": a '%' in the path would be read by Slurm as a file-name pattern "
                                "(%j, %A); choose a path without one");
}

}  // namespace

int cmd_campaign_slurm(const CampaignOptions& o) {
  static const std::regex partition("^[A-Za-z0-9._,-]{1,64}$");
  static const std::regex site_value("^[A-Za-z0-9._,:=+*/@&|()\\[\\]-]{1,128}$");
  if (o.shards < 1 || o.shards > 100000)
    throw std::invalid_argument("--shards " + std::to_string(o.shards) + ": expected a whole number in [1, 100000]");
  if (!o.partition.empty() && !std::regex_match(o.partition, partition))
    throw std::invalid_argument("--partition " + o.partition + ": expected a Slurm partition name (letters, digits, . _ , -)");
  if (!o.time.empty() && !slurm_minutes(o.time))
    throw std::invalid_argument("--time " + o.time + ": expected a Slurm time (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS)");
  if (o.cpus_per_task < 1 || o.cpus_per_task > 256)
    throw std::invalid_argument("--cpus-per-task " + std::to_string(o.cpus_per_task) + ": expected a whole number in [1, 256]");
  if (o.out_dir.empty()) throw std::invalid_argument("--out: the campaign directory is required");
  const std::vector<std::pair<std::string, std::string>> given_site = {
      {"account", o.account}, {"qos", o.qos}, {"mem", o.mem}, {"constraint", o.constraint}, {"gres", o.gres}};
  for (const auto& [key, value] : given_site)
    if (!value.empty() && !std::regex_match(value, site_value))
      throw std::invalid_argument("--" + key + " " + value + ": expected one word of letters, digits and . _ , : = + * / @ & | ( ) [ ] -");

  const Scenario s = load_sweep_scenario(o.scenario, o.sets, o.samples, o.sampling, o.seed);
  const long samples = static_cast<long>(draw_samples(s.uncertainty).size());
  if (o.shards > samples)
    throw std::invalid_argument("--shards " + std::to_string(o.shards) + ": more shards than the campaign's " +
                                std::to_string(samples) + " samples (a shard would run nothing); use at most " +
                                std::to_string(samples));
  const std::string yaml = scenario_to_yaml(s);
  const std::string hash = fnv1a64_hex(yaml);
  const fs::path dir = fs::absolute(o.out_dir).lexically_normal();
  refuse_percent(dir);
  const fs::path bin = fs::canonical("/proc/self/exe");
  // Told apart in squeue: the scenario's name and a hash of the scenario and the folder.
  const std::string name = job_name(s.name) + "-" + fnv1a64_hex(hash + "\n" + dir.string()).substr(0, 6);
  std::string preamble_text;
  if (!o.preamble.empty()) {
    try {
      preamble_text = read_file(o.preamble, 1 << 20);
    } catch (const std::exception& e) {
      throw std::invalid_argument("--preamble " + o.preamble + ": " + e.what());
    }
    if (preamble_text.find('\0') != std::string::npos)
      throw std::invalid_argument("--preamble " + o.preamble + ": not a text file of shell lines");
  }

  const nlohmann::json existing = read_manifest(dir);
  const bool resume = !existing.is_null() && existing.value("command", "") == "campaign";
  // The site's settings: as given now, else as the campaign kept them.
  nlohmann::json site = resume ? existing.value("campaign", nlohmann::json::object()).value("site", nlohmann::json::object())
                               : nlohmann::json::object();
  if (!site.is_object()) site = nlohmann::json::object();
  for (const auto& [key, value] : given_site)
    if (!value.empty()) site[key] = value;
  std::vector<std::string> site_args;
  for (const auto& [key, value] : site.items())
    if (value.is_string() && std::regex_match(value.get<std::string>(), site_value))
      site_args.push_back("--" + key + "=" + value.get<std::string>());
  const nlohmann::json identity = {{"scenario", s.name},  {"scenario_hash", hash}, {"shards", o.shards},
                                   {"partition", o.partition}, {"time", o.time}, {"cpus_per_task", o.cpus_per_task},
                                   {"job_name", name}, {"site", site}};

  // Preflight, before anything is written: the partition, the time against its limit and the site's
  // options as sbatch itself judges them (--test-only), the array against MaxArraySize.
  if (o.submit) {
    const std::string config = slurm({"scontrol", "show", "config"});
    std::smatch m;
    static const std::regex max_array("MaxArraySize\\s*=\\s*([0-9]+)");
    if (std::regex_search(config, m, max_array)) {
      const long max = std::stol(m[1].str());
      if (o.shards > max - 1)
        throw SchedulerError("--shards " + std::to_string(o.shards) + ": over this cluster's MaxArraySize " + std::to_string(max) +
                             " (array indices up to " + std::to_string(max - 1) + "); use at most " + std::to_string(max - 1) +
                             " shards, each running more samples");
    }
    // The time against the partition's limit (sbatch accepts a longer one where the site does not enforce
    // partition limits, and the job then waits forever).
    if (!o.time.empty()) {
      std::string part = o.partition;
      if (part.empty()) {  // the default partition: the one sinfo marks with '*'
        std::istringstream in(slurm({"sinfo", "-h", "-o", "%P"}));
        for (std::string line; std::getline(in, line);)
          if (!line.empty() && line.back() == '*') part = line.substr(0, line.size() - 1);
      }
      if (!part.empty()) {
        static const std::regex max_time("MaxTime=([^ \n]+)");
        const std::string info = slurm({"scontrol", "show", "partition", part});
        if (std::regex_search(info, m, max_time)) {
          const std::optional<double> limit = slurm_minutes(m[1].str());
          if (limit && *slurm_minutes(o.time) > *limit)
            throw SchedulerError("--time " + o.time + ": over partition " + part + "'s MaxTime=" + m[1].str() +
                                 "; choose a time within it or another --partition");
        }
      }
    }
    std::vector<std::string> test{"sbatch", "--test-only", "--array=1-" + std::to_string(o.shards),
                                  "--cpus-per-task=" + std::to_string(o.cpus_per_task), "--job-name=" + name};
    if (!o.partition.empty()) test.push_back("--partition=" + o.partition);
    if (!o.time.empty()) test.push_back("--time=" + o.time);
    test.insert(test.end(), site_args.begin(), site_args.end());
    test.insert(test.end(), {"--output=/dev/null", "--wrap=true"});
    slurm(test);
  }

  auto write_own = [&](const fs::path& into) {
    write_file_atomic(into / "campaign.sbatch", shard_script(name, o, dir, bin));
    write_file_atomic(into / "merge.sbatch", merge_script(name, o, dir, bin));
    if (!preamble_text.empty()) write_file_atomic(into / "preamble.sh", preamble_text);
    fs::create_directories(into / "logs");
  };
  nlohmann::json manifest;
  if (resume) {
    const nlohmann::json& was = existing.value("campaign", nlohmann::json::object());
    for (const char* field : {"scenario_hash", "shards"})
      if (was.value(field, nlohmann::json()) != identity[field])
        throw OutputError("campaign: " + o.out_dir + " holds a campaign with another " + field + " (" +
                          was.value(field, nlohmann::json()).dump() + ", now " + identity[field].dump() +
                          (std::string(field) == "scenario_hash" ? "; --set, --samples, --sampling and --seed change it" : "") +
                          "); choose a new --out for a new campaign");
    // The scripts and the preamble are rewritten below: one edited by hand would lose its edit. Site lines
    // belong in --preamble; a preamble edited in place is refused unless --preamble gives the new one.
    const nlohmann::json listed = existing.value("files", nlohmann::json::object());
    for (const char* f : {"campaign.sbatch", "merge.sbatch", "preamble.sh"}) {
      if (std::string(f) == "preamble.sh" && !o.preamble.empty()) continue;
      const fs::path p = dir / f;
      if (!fs::exists(p) || !listed.is_object() || !listed.contains(f)) continue;
      if (hash_of_file(p) != listed[f])
        throw OutputError("campaign: " + p.string() + " was edited since quadtrack wrote it, and a re-run would rewrite it; " +
                          "put site lines in a file given with --preamble (kept for every re-run), restore it, or choose " +
                          "a new --out");
    }
    // Same scenario and shards: the scripts are rewritten (partition, time and CPUs may change), and the
    // shards' copy of the scenario restored if it was deleted; one edited by hand is refused.
    const fs::path copy = dir / "scenario.yaml";
    if (!fs::exists(copy)) write_file_atomic(copy, yaml);
    else if (fnv1a64_hex(read_file(copy)) != hash)
      throw OutputError("campaign: " + copy.string() + " was edited since the campaign began (its shards would not " +
                        "be slices of one campaign); restore it or choose a new --out");
    write_own(dir);
    manifest = existing;
  } else {
    AtomicDirectory out(dir, "campaign", {o.scenario, o.preamble});  // refuses a directory that is not ours first
    write_file_atomic(out.staging() / "scenario.yaml", yaml);
    write_own(out.staging());
    out.manifest()["scenario"] = s.name;
    out.manifest()["scenario_hash"] = hash;
    out.manifest()["campaign"] = identity;
    out.manifest()["jobs"] = nlohmann::json::array();
    out.commit();
    manifest = read_manifest(dir);
  }
  for (const char* f : {"campaign.sbatch", "merge.sbatch"})
    fs::permissions(dir / f, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  // The manifest keeps what the campaign wrote (re-hashed: the scripts may have been rewritten), its
  // identity with the site's settings, and every job it submitted.
  auto save_manifest = [&] {
    manifest["campaign"] = identity;
    if (!manifest.contains("jobs") || !manifest["jobs"].is_array()) manifest["jobs"] = nlohmann::json::array();
    nlohmann::json files = nlohmann::json::object();
    for (const char* f : {"scenario.yaml", "campaign.sbatch", "merge.sbatch", "preamble.sh"})
      if (fs::is_regular_file(dir / f)) files[f] = fnv1a64_hex(read_file(dir / f));
    manifest["files"] = files;
    manifest["dirs"] = nlohmann::json::array({"logs"});
    write_file_atomic(dir / "quadtrack.json", manifest.dump(2) + "\n");
  };
  save_manifest();

  // Each shard: done, queued or running under a job this campaign submitted, or to (re)submit, and why.
  const nlohmann::json jobs = manifest["jobs"];
  std::vector<std::string> ids;
  for (const nlohmann::json& j : jobs)
    if (j.is_object() && j.value("id", "").size()) ids.push_back(j.value("id", ""));
  const std::map<std::string, QueueState> queue = o.submit ? queue_of(ids) : std::map<std::string, QueueState>{};
  auto task_in_queue = [&](const std::string& array, int k) -> const QueueState* {
    if (auto it = queue.find(array + "_" + std::to_string(k)); it != queue.end()) return &it->second;
    // A pending array not yet split is listed as ID_[1-4,7]: look inside the brackets.
    for (const auto& [key, st] : queue) {
      if (key.rfind(array + "_[", 0) != 0) continue;
      std::string spec = key.substr(array.size() + 2);
      if (!spec.empty() && spec.back() == ']') spec.pop_back();
      const auto pct = spec.find('%');
      if (pct != std::string::npos) spec.resize(pct);
      std::istringstream parts(spec);
      std::string part;
      while (std::getline(parts, part, ',')) {
        const auto dash = part.find('-');
        const int lo = std::atoi(part.c_str()), hi = dash == std::string::npos ? lo : std::atoi(part.c_str() + dash + 1);
        if (k >= lo && k <= hi) return &st;
      }
    }
    return nullptr;
  };
  std::vector<int> todo;
  std::vector<std::string> waiting_on;  // queued or running tasks the merge must wait for
  std::cout << "campaign " << s.name << ": " << o.shards << " shards in " << o.out_dir << " ("
            << (resume ? "existing" : "new") << "), job name " << name << "\n";
  for (int k = 1; k <= o.shards; ++k) {
    const fs::path shard = dir / ("shard_" + std::to_string(k));
    std::string status, why;
    // The latest array this campaign submitted with shard k in it.
    std::string array;
    for (const nlohmann::json& j : jobs)
      if (j.value("kind", "") == "array" && j.contains("shards") && j["shards"].is_array())
        for (const nlohmann::json& x : j["shards"])
          if (x == k) array = j.value("id", "");
    const QueueState* q = array.empty() ? nullptr : task_in_queue(array, k);
    if (shard_complete(shard, k, o.shards, hash)) {
      status = "done";
    } else if (q) {
      status = q->state == "PENDING" ? "queued" : "running";
      why = "job " + array + "_" + std::to_string(k) + " " + q->state + (q->reason.empty() || q->reason == "None" ? "" : " (" + q->reason + ")");
      waiting_on.push_back(array + "_" + std::to_string(k));
    } else {
      status = array.empty() ? "to submit" : "to resubmit";
      std::error_code ec;
      const std::string tampered = read_manifest(shard).is_null() ? "" : tampering(shard);
      if (!tampered.empty()) {
        // Changed after the sweep wrote it: merge would refuse it and, being no longer quadtrack's, the
        // resubmitted sweep too. It is moved aside (kept, never deleted) and run again.
        why = tampered;
        fs::path aside;
        for (int i = 1; i < 1000 && (aside.empty() || fs::symlink_status(aside, ec).type() != fs::file_type::not_found); ++i)
          aside = dir / ("shard_" + std::to_string(k) + ".refused-" + std::to_string(i));
        fs::rename(shard, aside);
        why += "; moved to " + aside.filename().string();
      } else if (!array.empty()) {
        const std::string task = array + "_" + std::to_string(k);
        const std::string state = o.submit ? accounting_state(task) : "";
        // Slurm's own output (a time limit, an out-of-memory kill), else the shard's (quadtrack's error).
        std::string log = slurm_log_reason(dir / "logs" / ("slurm-" + task + ".out"));
        if (log.empty()) log = slurm_log_reason(dir / "logs" / ("shard_" + std::to_string(k) + ".log"));
        why = "job " + task + " ended" + (state.empty() ? "" : " " + state) + (log.empty() ? "" : ": " + log) +
              (fs::exists(shard) ? " (its output is incomplete)" : " without its output");
      } else {
        why = fs::exists(shard) ? "its output is incomplete" : "not run yet";
      }
      todo.push_back(k);
    }
    if (o.shards <= 64 || status != "done")
      std::cout << "  shard " << k << ": " << status << (why.empty() ? "" : " (" + why + ")") << "\n";
  }
  std::cout << "  shards to run: " << (todo.empty() ? std::string("none") : array_spec(todo, o.shards)) << "\n";
  if (!o.submit && todo.empty()) {
    std::cout << "  every shard is done; to merge them by hand: sbatch " << sh((dir / "merge.sbatch").string()) << "\n";
    return 0;
  }

  std::vector<std::string> array_argv{"sbatch", "--parsable"};
  array_argv.insert(array_argv.end(), site_args.begin(), site_args.end());
  array_argv.push_back("--output=" + (dir / "logs" / "slurm-%A_%a.out").string());
  std::vector<std::string> merge_argv{"sbatch", "--parsable", "--kill-on-invalid-dep=yes"};
  merge_argv.insert(merge_argv.end(), site_args.begin(), site_args.end());
  merge_argv.push_back("--output=" + (dir / "logs" / "slurm-%j.out").string());
  if (!o.submit) {
    std::vector<std::string> a = array_argv, m = merge_argv;
    a.push_back("--array=" + array_spec(todo, o.shards));
    a.push_back((dir / "campaign.sbatch").string());
    m.push_back("--dependency=afterok:ARRAY_ID");
    m.push_back((dir / "merge.sbatch").string());
    std::cout << "  submit with --submit, or by hand:\n    " << joined(a) << "\n    " << joined(m) << "\n";
    return 0;
  }
  // A merge still queued or running, with nothing new to wait for, is left to finish.
  std::string merge_queued;
  for (const nlohmann::json& j : jobs)
    if (j.value("kind", "") == "merge" && queue.count(j.value("id", ""))) merge_queued = j.value("id", "");
  std::string array_id;
  if (!todo.empty()) {
    array_argv.push_back("--array=" + array_spec(todo, o.shards));
    array_argv.push_back((dir / "campaign.sbatch").string());
    array_id = submit(array_argv);
    manifest["jobs"].push_back({{"kind", "array"}, {"id", array_id}, {"shards", todo}, {"submitted_utc", utc_timestamp()}});
    save_manifest();
    std::cout << "  submitted shards " << array_spec(todo, o.shards) << " as job array " << array_id << "\n";
    waiting_on.push_back(array_id);
  }
  std::string merge_id;
  if (!array_id.empty() || merge_queued.empty()) {
    if (!merge_queued.empty()) slurm({"scancel", merge_queued});  // it waited on what is now resubmitted
    std::string dep;
    for (const std::string& w : waiting_on) dep += ":" + w;
    if (!dep.empty()) merge_argv.push_back("--dependency=afterok" + dep);
    merge_argv.push_back((dir / "merge.sbatch").string());
    merge_id = submit(merge_argv);
    manifest["jobs"].push_back({{"kind", "merge"}, {"id", merge_id}, {"after", waiting_on}, {"submitted_utc", utc_timestamp()}});
    save_manifest();
    std::cout << "  submitted the merge as job " << merge_id << (dep.empty() ? "" : " (after the shards succeed)") << "\n";
  } else {
    std::cout << "  the merge is already queued as job " << merge_queued << "; nothing submitted\n";
  }
  std::set<std::string> arrays;  // every job of the campaign still to finish: the arrays waited on, the merge
  for (const std::string& w : waiting_on) arrays.insert(w.substr(0, w.find('_')));
  std::string watch;
  for (const std::string& job : arrays) watch += job + ",";
  watch += merge_id.empty() ? merge_queued : merge_id;
  std::cout << "  watch:   squeue -j " << watch << "\n"
            << "  history: sacct -j " << watch << " (where the cluster keeps accounting)\n"
            << "  logs:    " << sh((dir / "logs").string()) << "; results: " << sh((dir / "merged").string()) << "\n"
            << "  run this command again at any time: it reports each shard and submits only what is neither done nor queued\n";
  return 0;
}

}  // namespace quadtrack
