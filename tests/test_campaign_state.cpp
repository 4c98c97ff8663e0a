// `quadtrack campaign slurm` against fake Slurm clients: small bash scripts named squeue, sbatch, sacct,
// scontrol, sinfo and scancel in a folder that is the child's whole PATH (so no real Slurm is ever
// reached), each logging its call. They fail, hang, answer late or oddly as a cluster does, and the
// command must report what the scheduler said, never guess from a failure.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <map>
#include <optional>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"

extern char** environ;

namespace {

using namespace quadtrack::cli_test;

const std::string kScenario = kScenarios + "circle_uncertainty.yaml";

/// A folder with the fake clients and the campaign; removed with everything in it.
class FakeSlurm {
 public:
  explicit FakeSlurm(const std::string& name) : root_(scratch_dir("quadtrack_fake_slurm_", name)) {
    fs::create_directories(bin());
    // Working defaults: a cluster that accepts everything and numbers jobs from 101.
    set("scontrol", R"(case "$*" in
  "show config") echo "MaxArraySize            = 1001" ;;
  "show partition"*) echo "PartitionName=debug MaxTime=UNLIMITED" ;;
  *) echo "slurm_load_jobs error: Invalid job id specified" >&2; exit 1 ;;
esac)");
    set("sinfo", "echo 'debug*'");
    set("sacct", "exit 0");
    set("scancel", "exit 0");
    set("squeue", "exit 0");
    set("sbatch", kCountingSbatch);
  }
  ~FakeSlurm() { fs::remove_all(root_); }

  static constexpr const char* kCountingSbatch = R"(case "$*" in *--test-only*) echo "sbatch: Job 1 to start" >&2; exit 0 ;; esac
n=$(cat "$FAKE/count" 2>/dev/null || echo 100); n=$((n+1)); echo $n > "$FAKE/count"; echo $n)";

  /// Client `name` runs `body` (bash) after logging "name args" to calls.
  void set(const std::string& name, const std::string& body) {
    write(bin() / name, "#!/bin/bash\nPATH=/usr/bin:/bin\nFAKE='" + root_.string() + "'\necho \"" + name +
                            " $*\" >> \"$FAKE/calls\"\n" + body + "\n");
    fs::permissions(bin() / name, fs::perms::owner_all);
  }
  void remove(const std::string& name) { fs::remove(bin() / name); }

  fs::path bin() const { return root_ / "bin"; }
  fs::path dir() const { return root_ / "campaign"; }
  fs::path root() const { return root_; }
  /// How many calls of `client` (a prefix such as "sbatch --parsable") were logged.
  int calls(const std::string& prefix) const {
    std::istringstream in(read(root_ / "calls"));
    int n = 0;
    for (std::string line; std::getline(in, line);) n += line.rfind(prefix, 0) == 0;
    return n;
  }

  /// The command line: env with PATH the fake folder alone, then quadtrack and its arguments.
  std::vector<std::string> argv(std::vector<std::string> args, const std::vector<std::string>& env = {}) const {
    std::vector<std::string> a{"/usr/bin/env", "PATH=" + bin().string()};
    a.insert(a.end(), env.begin(), env.end());
    a.push_back(QUADTRACK_BIN);
    a.insert(a.end(), {"campaign", "slurm", kScenario, "--samples", "4", "--shards", "2", "--out", dir().string()});
    a.insert(a.end(), args.begin(), args.end());
    return a;
  }

  Result run(const std::vector<std::string>& args, const std::vector<std::string>& env = {}) const {
    Result r;
    // Bounded: on a build that waits on a hung client the test fails instead of stalling.
    r.code = quadtrack::run_process(argv(args, env), {.output = &r.output, .timeout_s = 60});
    return r;
  }

  nlohmann::json manifest() const { return nlohmann::json::parse(read(dir() / "quadtrack.json")); }

 private:
  fs::path root_;
};

bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

/// The campaign submitted once (array 101 with shards 1-2, merge 102), as the first run leaves it.
void submit_once(FakeSlurm& f, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{"--submit"};
  args.insert(args.end(), extra.begin(), extra.end());
  const Result r = f.run(args);
  ASSERT_EQ(r.code, 0) << r.output;
  ASSERT_TRUE(has(r.output, "as job array 101")) << r.output;
  ASSERT_EQ(f.calls("sbatch --parsable"), 2);
}

/// Starts `argv` with its output into `log`; its pid.
pid_t spawn(const std::vector<std::string>& argv, const fs::path& log) {
  std::vector<char*> a;
  for (const std::string& s : argv) a.push_back(const_cast<char*>(s.c_str()));
  a.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = -1;
  posix_spawn(&pid, a[0], &fa, nullptr, a.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

/// The exit status of `pid` if it ends within `seconds`.
std::optional<int> wait_within(pid_t pid, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return std::nullopt;
}

bool wait_for_file(const fs::path& p, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(p) && !read(p).empty()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

bool alive(pid_t pid) { return ::kill(pid, 0) == 0; }

}  // namespace

// The controller unreachable: running shards are unknown (with squeue's message), nothing is submitted,
// --submit exits 1; without --submit the report says unknown too, never "to resubmit".
TEST(CampaignState, UnreachableControllerLeavesShardsUnknownAndSubmitsNothing) {
  FakeSlurm f("unreachable");
  submit_once(f);
  f.set("squeue", "echo 'slurm_load_jobs error: Unable to contact slurm controller (connect failure)' >&2; exit 1");
  const Result r = f.run({"--submit"});
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "shard 1: unknown")) << r.output;
  EXPECT_TRUE(has(r.output, "Unable to contact slurm controller")) << r.output;
  EXPECT_FALSE(has(r.output, "to resubmit")) << r.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 2) << "nothing submitted again";
  const Result look = f.run({});
  EXPECT_EQ(look.code, 0) << look.output;
  EXPECT_TRUE(has(look.output, "shard 2: unknown")) << look.output;
  EXPECT_FALSE(has(look.output, "--array=")) << look.output;
}

// squeue that exits 0 but answers in no form it was asked for (a garbage line, two fields, an error on
// stderr with no lines) gave no answer: unknown, and nothing submitted. A state squeue still lists after
// the job ended (FAILED, TIMEOUT) is "ended", never "running".
TEST(CampaignState, AnAnswerSqueueDidNotGiveIsUnknownAndAnEndedStateIsNotRunning) {
  FakeSlurm f("garbage");
  submit_once(f);
  for (const char* body : {"echo 'garbage line'", "echo '101_1|RUNNING'", "echo 'squeue: error: Socket timed out' >&2"}) {
    f.set("squeue", body);
    const Result r = f.run({"--submit"});
    EXPECT_EQ(r.code, 1) << body << "\n" << r.output;
    EXPECT_TRUE(has(r.output, "shard 1: unknown")) << body << "\n" << r.output;
    EXPECT_EQ(f.calls("sbatch --parsable"), 2) << body << ": nothing submitted again";
  }
  f.set("squeue", "printf '101_1|FAILED|NonZeroExitCode\\n101_2|RUNNING|None\\n'");
  const Result r = f.run({});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_FALSE(has(r.output, "shard 1: running")) << r.output;
  EXPECT_TRUE(has(r.output, "shard 1: to resubmit")) << r.output;
  EXPECT_TRUE(has(r.output, "shard 2: running")) << r.output;
}

// Without --submit, squeue is asked too: queued and running shards are shown so, with no sbatch line
// that would submit them twice; with squeue absent they are unknown, not "to resubmit".
TEST(CampaignState, ReportWithoutSubmitAsksSqueue) {
  FakeSlurm f("report");
  submit_once(f);
  f.set("squeue", "printf '101_1|RUNNING|None\\n101_2|PENDING|Priority\\n102|PENDING|Dependency\\n'");
  const Result r = f.run({});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "shard 1: running (job 101_1 RUNNING)")) << r.output;
  EXPECT_TRUE(has(r.output, "shard 2: queued (job 101_2 PENDING (Priority))")) << r.output;
  EXPECT_FALSE(has(r.output, "--array=")) << r.output;
  f.remove("squeue");
  const Result absent = f.run({});
  EXPECT_EQ(absent.code, 0) << absent.output;
  EXPECT_TRUE(has(absent.output, "shard 1: unknown (job 101_1: squeue was not found on PATH")) << absent.output;
  EXPECT_FALSE(has(absent.output, "to resubmit") || has(absent.output, "--array=")) << absent.output;
  // Shard 2 never submitted, shard 1 unknown: the line to run by hand covers shard 2 alone, and says why.
  nlohmann::json m = f.manifest();
  m["jobs"][0]["shards"] = {1};
  write(f.dir() / "quadtrack.json", m.dump(2));
  const Result mixed = f.run({});
  EXPECT_EQ(mixed.code, 0) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "shard 1: unknown") && has(mixed.output, "shard 2: to submit")) << mixed.output;
  EXPECT_TRUE(has(mixed.output, "'--array=2'") && has(mixed.output, "shard 2 only: the unknown")) << mixed.output;
}

// A hung squeue: SIGTERM ends the command within a second (as an interrupt, 128 + 15), its child's group
// killed; a squeue that does not answer within QUADTRACK_SLURM_TIMEOUT_S leaves the shards unknown.
TEST(CampaignState, HungSchedulerCallIsBoundedBySignalsAndTimeout) {
  FakeSlurm f("hung");
  submit_once(f);
  f.set("squeue", "echo $$ > \"$FAKE/squeue.pid\"; exec sleep 300");
  const pid_t pid = spawn(f.argv({"--submit"}), f.root() / "out.log");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(wait_for_file(f.root() / "squeue.pid", 30)) << read(f.root() / "out.log");  // (a cold start of the binary)
  const pid_t hung = std::stoi(read(f.root() / "squeue.pid"));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // it is waiting on the hung squeue now
  ::kill(pid, SIGTERM);
  // 2 s: the command's own bound is 1 s (0.3 s of grace for the child, then SIGKILL), with slack for a busy machine.
  const std::optional<int> code = wait_within(pid, 2.0);
  if (!code) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
  }
  const bool child_left = alive(hung);
  if (child_left) ::kill(hung, SIGKILL);
  ASSERT_TRUE(code.has_value()) << "still running 2 s after SIGTERM: " << read(f.root() / "out.log");
  EXPECT_EQ(*code, 128 + SIGTERM) << read(f.root() / "out.log");
  EXPECT_FALSE(child_left) << "the hung squeue outlived the command";
  EXPECT_EQ(f.calls("sbatch --parsable"), 2);

  fs::remove(f.root() / "squeue.pid");
  const auto t0 = std::chrono::steady_clock::now();
  const Result r = f.run({"--submit"}, {"QUADTRACK_SLURM_TIMEOUT_S=1"});
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (fs::exists(f.root() / "squeue.pid") && alive(std::stoi(read(f.root() / "squeue.pid"))))
    ::kill(std::stoi(read(f.root() / "squeue.pid")), SIGKILL);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "shard 1: unknown")) << r.output;
  EXPECT_TRUE(has(r.output, "no answer within 1 s")) << r.output;
  EXPECT_LT(took, 20) << "one 1 s timeout, not 300 s of sleep (20: a loaded machine's start-up)";
  EXPECT_EQ(f.calls("sbatch --parsable"), 2);
  const Result bad = f.run({}, {"QUADTRACK_SLURM_TIMEOUT_S=soon"});
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_TRUE(has(bad.output, "QUADTRACK_SLURM_TIMEOUT_S=soon")) << bad.output;
}

// sbatch's id is read from its stdout alone: a site plugin's INFO line on stderr changes nothing.
TEST(CampaignState, SbatchInfoOnStderrDoesNotHideTheJobId) {
  FakeSlurm f("info");
  f.set("sbatch", "echo 'INFO: your account has 10000 core-hours left' >&2\n" + std::string(FakeSlurm::kCountingSbatch));
  const Result r = f.run({"--submit"});
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "as job array 101")) << r.output;
  EXPECT_TRUE(has(r.output, "the merge as job 102")) << r.output;
  const nlohmann::json jobs = f.manifest()["jobs"];
  ASSERT_EQ(jobs.size(), 2u) << jobs;
  EXPECT_EQ(jobs[0]["id"], "101");
}

// sbatch exited 0 but printed no id: the array may exist. It is recorded as a submission of unknown id
// (exit 1, no merge); the next run submits nothing for it until --forget-unknown.
TEST(CampaignState, SubmissionWithoutAnIdIsRecordedNotRepeated) {
  FakeSlurm f("noid");
  f.set("sbatch", "case \"$*\" in *--test-only*) exit 0 ;; esac\necho 'INFO: submitted' >&2");
  const Result r = f.run({"--submit"});
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_TRUE(has(r.output, "its job id is unknown")) << r.output;
  EXPECT_TRUE(has(r.output, "no merge submitted")) << r.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 1);
  const nlohmann::json jobs = f.manifest()["jobs"];
  ASSERT_EQ(jobs.size(), 1u) << jobs;
  EXPECT_EQ(jobs[0]["id"], "");
  f.set("sbatch", FakeSlurm::kCountingSbatch);
  const Result again = f.run({"--submit"});
  EXPECT_EQ(again.code, 1) << again.output;
  EXPECT_TRUE(has(again.output, "shard 1: unknown")) << again.output;
  EXPECT_TRUE(has(again.output, "squeue --me") && has(again.output, "--forget-unknown")) << again.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 1) << "nothing submitted again";
  const Result forget = f.run({"--submit", "--forget-unknown"});
  EXPECT_EQ(forget.code, 0) << forget.output;
  EXPECT_TRUE(has(forget.output, "forgot the array")) << forget.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 3);
}

// A task that could not start on its node (the campaign folder not mounted there: no log of its own)
// is reported with what scontrol still knows: its state, reason and node.
TEST(CampaignState, EndedTaskIsReportedWithScontrolsStateReasonAndNode) {
  FakeSlurm f("launch");
  submit_once(f);
  f.set("squeue", "echo 'slurm_load_jobs error: Invalid job id specified' >&2; exit 1");
  f.set("scontrol", R"(case "$*" in
  "-o show job 101") echo "JobId=103 ArrayJobId=101 ArrayTaskId=1 JobName=qt JobState=FAILED Reason=JobLaunchFailure Dependency=(null) NodeList=c2 BatchHost=c2"
                     echo "JobId=101 ArrayJobId=101 ArrayTaskId=2 JobName=qt JobState=FAILED Reason=JobLaunchFailure Dependency=(null) NodeList=c2 BatchHost=c2" ;;
  *) echo "slurm_load_jobs error: Invalid job id specified" >&2; exit 1 ;;
esac)");
  const Result r = f.run({});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "shard 1: to resubmit (job 101_1 ended FAILED (JobLaunchFailure) on node c2")) << r.output;
  EXPECT_TRUE(has(r.output, "--array=1-2")) << r.output;
}

// A shard killed by its time limit is not resubmitted with the same --time (exit 2 with the advice); with a
// longer one it is, saying so. A zero --time (Slurm: no limit) is refused.
TEST(CampaignState, TimedOutShardWaitsForALongerTime) {
  FakeSlurm f("timeout");
  submit_once(f, {"--time", "10"});
  f.set("squeue", "exit 0");  // the array has left the queue
  f.set("sacct", "printf '101_1|TIMEOUT\\n101_2|TIMEOUT\\n102|CANCELLED by 0\\n'");
  const Result same = f.run({"--submit", "--time", "10"});
  EXPECT_EQ(same.code, 2) << same.output;
  EXPECT_TRUE(has(same.output, "shard 1: timed out (job 101_1 ended TIMEOUT")) << same.output;
  EXPECT_TRUE(has(same.output, "--time 10) is too short")) << same.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 2) << "nothing resubmitted with the same --time";
  const Result longer = f.run({"--submit", "--time", "30"});
  EXPECT_EQ(longer.code, 0) << longer.output;
  EXPECT_TRUE(has(longer.output, "resubmitted with --time 30 instead of 10")) << longer.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 4);
  for (const char* zero : {"0", "0:0", "00:00:00", "0-0"}) {
    FakeSlurm z(std::string("zero") + std::to_string(std::string(zero).size()));
    const Result r = z.run({"--time", zero});
    EXPECT_EQ(r.code, 2) << zero << ": " << r.output;
    EXPECT_TRUE(has(r.output, std::string("--time ") + zero)) << r.output;
    EXPECT_FALSE(fs::exists(z.dir())) << zero;
  }
}

// A changed --preamble goes to a file of its own that only the scripts written now source (sbatch keeps a
// queued job's script as submitted); --no-preamble drops it for new submissions.
TEST(CampaignState, ChangedPreambleReachesOnlyNewSubmissions) {
  FakeSlurm f("preamble");
  write(f.root() / "a.sh", "export SITE=a\n");
  write(f.root() / "b.sh", "export SITE=b\n");
  const Result a = f.run({"--preamble", (f.root() / "a.sh").string()});
  ASSERT_EQ(a.code, 0) << a.output;
  const std::string first = f.manifest()["campaign"]["preamble"];
  EXPECT_TRUE(has(read(f.dir() / "campaign.sbatch"), "source \"$campaign/" + first + "\"")) << read(f.dir() / "campaign.sbatch");
  const Result b = f.run({"--preamble", (f.root() / "b.sh").string()});
  ASSERT_EQ(b.code, 0) << b.output;
  const std::string second = f.manifest()["campaign"]["preamble"];
  EXPECT_NE(first, second);
  EXPECT_EQ(read(f.dir() / first), "export SITE=a\n") << "the queued tasks' preamble is kept as it was";
  EXPECT_EQ(read(f.dir() / second), "export SITE=b\n");
  EXPECT_TRUE(has(b.output, "preamble: " + second + " (changed")) << b.output;
  EXPECT_TRUE(has(read(f.dir() / "merge.sbatch"), second)) << read(f.dir() / "merge.sbatch");
  const Result kept = f.run({});
  EXPECT_TRUE(has(kept.output, "preamble: " + second + "\n")) << kept.output;
  const Result none = f.run({"--no-preamble"});
  ASSERT_EQ(none.code, 0) << none.output;
  EXPECT_TRUE(has(none.output, "preamble: none")) << none.output;
  EXPECT_FALSE(has(read(f.dir() / "campaign.sbatch"), "source")) << read(f.dir() / "campaign.sbatch");
}

// Right after a successful merge a re-run reports "merged" and submits nothing (not the merge again).
TEST(CampaignState, CompleteMergeIsNotSubmittedAgain) {
  FakeSlurm f("merged");
  submit_once(f, {"--set", "duration_s=2"});
  for (int k = 1; k <= 2; ++k)
    ASSERT_EQ(quadtrack::run_process({QUADTRACK_BIN, "sweep", (f.dir() / "scenario.yaml").string(), "--shard",
                                      std::to_string(k) + "/2", "--threads", "1", "--no-figures", "--out",
                                      (f.dir() / ("shard_" + std::to_string(k))).string()}, {.quiet = true}),
              0);
  ASSERT_EQ(quadtrack::run_process({QUADTRACK_BIN, "merge", (f.dir() / "shard_1").string(), (f.dir() / "shard_2").string(),
                                    "--out", (f.dir() / "merged").string()}, {.quiet = true}),
            0);
  const Result r = f.run({"--submit", "--set", "duration_s=2"});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(has(r.output, "is the complete merge of the 2 shards; nothing to submit")) << r.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 2) << "the merge was submitted again";
  // A merge changed by hand is no longer the campaign's: the merge is submitted again.
  write(f.dir() / "merged" / "summary.json", "{}\n");
  const Result tampered = f.run({"--submit", "--set", "duration_s=2"});
  EXPECT_EQ(tampered.code, 0) << tampered.output;
  EXPECT_EQ(f.calls("sbatch --parsable"), 3);
}

// 10^7 samples are counted, not drawn (870 MB): the campaign is written within 1 GB of address space.
TEST(CampaignState, TenMillionSamplesAreCountedNotDrawn) {
  FakeSlurm f("huge");
  Result r;
  r.code = quadtrack::run_process({"bash", "-c", "ulimit -v 1000000; exec \"$0\" \"$@\"", QUADTRACK_BIN, "campaign", "slurm",
                                   kScenario, "--samples", "10000000", "--shards", "4", "--out", f.dir().string()},
                                  {.output = &r.output, .timeout_s = 60});
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::is_regular_file(f.dir() / "campaign.sbatch")) << r.output;
}
