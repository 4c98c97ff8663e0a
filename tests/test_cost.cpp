// What a hostile number costs: a --threads count above what the address space holds, a run whose record
// does not fit in memory. Each must end as a clear error with the command's staging folder removed, never
// as std::terminate or a run flown after the machine already failed.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fstream>
#include <regex>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "cli_support.hpp"
#include "experiments/runner.hpp"

namespace fs = std::filesystem;

namespace {

using namespace quadtrack::cli_test;

// 1,000,000 KiB of address space: the program with two threads runs well within it, 256 thread stacks of
// 8 MiB do not fit.
const std::string kLimitKiB = "1000000";

/// The binary run under `ulimit -v kLimitKiB` (the limit is set in a shell that then execs the binary, so
/// only the child has it).
Result q_limited(std::vector<std::string> args) {
  args.insert(args.begin(), {"bash", "-c", "ulimit -v " + kLimitKiB + "; exec \"$0\" \"$@\"", QUADTRACK_BIN});
  Result r;
  r.code = quadtrack::run_process(args, {.output = &r.output});
  return r;
}

std::vector<std::string> sweep_args(const fs::path& out, const std::string& threads) {
  return {"sweep", kScenarios + "circle_uncertainty.yaml", "--samples", "256", "--threads", threads,
          "--set", "duration_s=1", "--no-figures", "--out", out.string()};
}

/// The command failed cleanly: no abort, nothing at `out`, no staging folder beside it.
void expect_clean_failure(const Result& r, const fs::path& out) {
  EXPECT_NE(r.output.find("--threads"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("terminate"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out)) << out;
  EXPECT_EQ(leftovers(out.parent_path()), 0);
}

TEST(Cost, ThreadCountAboveWhatTheAddressSpaceHoldsIsRefusedBeforeAnyRun) {
  // Before: each aborted with "terminate called without an active exception" (exit 134), leaving its
  // staging folder, when a thread could not be created while others of the pool were joinable.
  const fs::path dir = scratch_dir("quadtrack_cost_", "refused");
  const std::vector<std::vector<std::string>> commands = {
      sweep_args(dir / "sweep", "256"),
      {"reproduce", "--scenarios", kScenarios, "--threads", "256", "--no-figures", "--out", (dir / "reproduce").string()},
      {"tune-baseline", kScenarios + "paper_circle.yaml", kScenarios + "paper_circle_baseline.yaml", "--threads", "256"},
      {"compare", kScenarios + "hover_steps.yaml", "--no-tune", "--no-vertices", "--no-figures", "--threads", "256",
       "--out", (dir / "compare").string()},
  };
  for (const auto& args : commands) {
    SCOPED_TRACE(args[0]);
    const Result r = q_limited(args);
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("256 threads do not fit"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("ulimit -v"), std::string::npos) << r.output;
    EXPECT_TRUE(std::regex_search(r.output, std::regex("use --threads [0-9]+ or fewer"))) << r.output;
    expect_clean_failure(r, dir / args[0]);
  }
}

TEST(Cost, FewThreadsUnderTheSameLimitSucceed) {
  // The limit is not simply too low for the program: the same sweep on 2 threads completes under it.
  const fs::path dir = scratch_dir("quadtrack_cost_", "few");
  const Result r = q_limited(sweep_args(dir / "out", "2"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(dir / "out" / "runs.csv"));
  EXPECT_EQ(leftovers(dir), 0);
}

TEST(Cost, ACountAtTheLimitEndsCleanlyWhateverTheSystemGives) {
  // The bound keeps half the free address space for the runs, but malloc's per-thread arenas also take
  // their share, so at the bound a thread may still fail to start (it did in about half the tries). Then
  // the pool joins the started threads and the command fails with exit 1; it never aborts.
  const fs::path dir = scratch_dir("quadtrack_cost_", "edge");
  const Result refused = q_limited(sweep_args(dir / "out", "256"));
  std::smatch m;
  ASSERT_TRUE(std::regex_search(refused.output, m, std::regex("use --threads ([0-9]+) or fewer"))) << refused.output;
  const std::string bound = m[1];
  for (int attempt = 0; attempt < 4; ++attempt) {
    const Result r = q_limited(sweep_args(dir / "out", bound));
    if (r.code == 0) {
      EXPECT_TRUE(fs::exists(dir / "out" / "runs.csv"));
      fs::remove_all(dir / "out");
    } else {
      EXPECT_TRUE(r.code == 1 || r.code == 2) << r.output;
      if (r.code == 1) {
        EXPECT_NE(r.output.find("cannot start thread"), std::string::npos) << r.output;
      }
      expect_clean_failure(r, dir / "out");
    }
    EXPECT_EQ(leftovers(dir), 0);
  }
}

TEST(Cost, AThreadThatCannotStartStopsThePoolWithoutTerminate) {
  // In a child process (the limit is the process's): the first body run lowers RLIMIT_AS to what is mapped
  // plus half a thread's stack, so the pool's next thread cannot get its stack while the heap keeps room
  // for the pool's own bookkeeping and its error message (at exactly what is mapped, a malloc that has to
  // grow its arena could fail first and come out as std::bad_alloc, exit 4, on a loaded machine). Starting
  // 1000 threads takes far longer than the first one takes to reach its body, so the failure comes while
  // the pool is still starting threads.
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::atomic<bool> lowered{false};
    std::atomic<int> ran{0};
    try {
      quadtrack::parallel_for(100000, 1000, [&](std::size_t) {
        if (!lowered.exchange(true)) {
          std::ifstream statm("/proc/self/statm");
          long pages = 0;
          statm >> pages;
          const rlim_t mapped = static_cast<rlim_t>(pages) * static_cast<rlim_t>(::sysconf(_SC_PAGESIZE));
          std::size_t stack = 8u << 20;  // pthread's default, which glibc takes from RLIMIT_STACK
          pthread_attr_t attr;
          if (::pthread_attr_init(&attr) == 0) {
            ::pthread_attr_getstacksize(&attr, &stack);
            ::pthread_attr_destroy(&attr);
          }
          rlimit lim{mapped + stack / 2, RLIM_INFINITY};
          ::setrlimit(RLIMIT_AS, &lim);
        }
        ++ran;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // so that what ran shows when the pool stopped
      });
    } catch (const quadtrack::ResourceExhausted& e) {
      const std::string what = e.what();
      const bool named = what.find("cannot start thread") != std::string::npos &&
                         what.find("of 1000: ") != std::string::npos && what.find("use fewer --threads") != std::string::npos;
      // Stopped: far fewer than all indices ran (each started thread finishes only the one it holds).
      if (!named) std::fprintf(stderr, "message: %s\n", what.c_str());
      if (ran.load() >= 100000) std::fprintf(stderr, "every index ran: the pool did not stop\n");
      ::_exit(named && ran.load() < 100000 ? 42 : 3);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "not ResourceExhausted: %s\n", e.what());
      ::_exit(4);
    } catch (...) {
      ::_exit(4);
    }
    ::_exit(5);  // every thread started: the limit was lowered too late
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child was killed by signal " << WTERMSIG(status) << " (6: std::terminate)";
  EXPECT_EQ(WEXITSTATUS(status), 42);
}

TEST(Cost, CompareStopsAtItsFirstOutOfMemory) {
  // 3,000 s logged at 1 kHz: each record needs ~1.1 GiB, more than the limit. Before, the bad_alloc came
  // out as "internal error: std::bad_alloc" with no word of which run or what to lower.
  const fs::path dir = scratch_dir("quadtrack_cost_", "compare");
  const auto start = std::chrono::steady_clock::now();
  const Result r = q_limited({"compare", kScenarios + "hover_steps.yaml", "--controllers", "underactuated_hinf,cascade_pid",
                              "--no-tune", "--no-vertices", "--no-figures", "--threads", "1", "--set", "duration_s=3000",
                              "--set", "simulation.log_rate_hz=1000", "--out", (dir / "out").string()});
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("compare: out of memory while running hover_steps__underactuated_hinf (its record needs ~"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("lower simulation.log_rate_hz or duration_s"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("cascade_pid"), std::string::npos) << r.output;  // the second run is never named
  EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
  // The record is reserved before the first step: the failure is immediate. One such run takes ~5 s here;
  // 30 s leaves room for a loaded 2-core machine and still fails a compare that flew on.
  EXPECT_LT(elapsed, 30.0);
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_EQ(leftovers(dir), 0);
}

TEST(Cost, CompareHoldsARecordPerThreadNotPerRun) {
  // Two runs of 300 s logged at 1 kHz: ~110 MiB of record each. Under 200 MiB of address space one fits
  // and two do not. Before, compare kept every run's record until all had flown and failed on the second
  // (exit 1, "internal error: std::bad_alloc"); it now writes each run's files as it ends and lets its
  // record go, so one thread holds one record at a time.
  const fs::path dir = scratch_dir("quadtrack_cost_", "compare_two");
  std::vector<std::string> args{"bash", "-c", "ulimit -v 204800; exec \"$0\" \"$@\"", QUADTRACK_BIN,
                                "compare", kScenarios + "hover_steps.yaml", "--controllers", "underactuated_hinf,cascade_pid",
                                "--no-tune", "--no-vertices", "--no-figures", "--threads", "1", "--set", "duration_s=300",
                                "--set", "simulation.log_rate_hz=1000", "--out", (dir / "out").string()};
  Result r;
  r.code = quadtrack::run_process(args, {.output = &r.output});
  EXPECT_EQ(r.code, 0) << r.output;
  for (const char* run : {"hover_steps__underactuated_hinf", "hover_steps__cascade_pid"}) {
    const fs::path csv = dir / "out" / "runs" / run / "trajectory.csv";
    ASSERT_TRUE(fs::exists(csv)) << csv;
    EXPECT_GT(fs::file_size(csv), 50u << 20) << csv;  // the whole log was written, 300,001 rows
  }
  EXPECT_EQ(leftovers(dir), 0);
  fs::remove_all(dir);  // ~200 MB
}

}  // namespace
