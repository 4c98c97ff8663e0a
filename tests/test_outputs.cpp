// The run's sinks and files: streaming metrics and the streamed log give exactly what the stored record
// gives; a kept record is refused up front beyond its memory budget; child processes get their
// arguments unparsed.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "scratch.hpp"
#include "io/outputs.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"

namespace quadtrack {
namespace {

namespace fs = std::filesystem;

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

Scenario short_helix() {
  Scenario s = load_scenario(kScenarios + "paper_helix.yaml");
  s.duration_s = 6.0;  // past the first disturbance (t = 5 s), so saturation and steps are exercised
  return s;
}

std::string csv_of(const SimResult& sim, long every) {
  std::ostringstream os;
  write_trajectory_csv(os, sim, every);
  return os.str();
}

TEST(Outputs, MetricsAreTheSameWhateverTheRunKeeps) {
  const Scenario s = short_helix();
  const RunOutput none = run_scenario(s, Record::none), log = run_scenario(s, Record::log_rate),
                  full = run_scenario(s, Record::full_rate);
  // Bit-for-bit: the accumulator sees the same rows in the same order in all three.
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(none.metrics.ise[i], full.metrics.ise[i]);
    EXPECT_EQ(log.metrics.iae[i], full.metrics.iae[i]);
    EXPECT_EQ(none.metrics.max_abs_error[i], full.metrics.max_abs_error[i]);
  }
  EXPECT_EQ(none.sim.steps, 6001);
  EXPECT_EQ(none.sim.saturated_steps, full.sim.saturated_steps);
  EXPECT_GT(none.sim.saturated_steps, 0);  // the 0.5 rad initial yaw error saturates the yaw torque
  EXPECT_TRUE(none.sim.record.empty());
  EXPECT_EQ(full.sim.record.size(), 6001u);
  EXPECT_EQ(log.sim.record.size(), 601u);  // 100 Hz over 6 s, both ends
  // And the same as the stored-record function over the full record.
  const TrackingMetrics again = compute_metrics(full.sim.record);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(again.ise[i], full.metrics.ise[i]);
}

TEST(Outputs, TheStreamedLogIsByteIdenticalToTheLogOfTheStoredRecord) {
  Scenario s = short_helix();
  s.duration_s = 6.0005;  // 6000.5 steps: the last row (t = 6.001 s) is off the 10-step log stride
  const fs::path file = quadtrack::test_tmp() / "quadtrack_streamed.csv";
  CsvLogSink sink(file, log_every(s));
  const RunOutput streamed = run_scenario(s, Record::none, &sink);
  sink.close();
  std::ifstream in(file, std::ios::binary);
  std::stringstream got;
  got << in.rdbuf();
  const RunOutput full = run_scenario(s, Record::full_rate), log = run_scenario(s, Record::log_rate);
  const std::string expected = csv_of(full.sim, log_every(s));
  EXPECT_EQ(got.str(), expected);
  EXPECT_EQ(csv_of(log.sim, log_every(s)), expected);
  // The last row is the run's last step, written once.
  const std::string last = expected.substr(expected.rfind('\n', expected.size() - 2) + 1);
  EXPECT_EQ(last.rfind("6.001000,", 0), 0u) << last;
}

TEST(Outputs, AKeptRecordOverItsBudgetIsRefusedBeforeTheRun) {
  Scenario s = short_helix();
  s.duration_s = 1e5;  // 1e8 steps at full rate: ~30 GB of rows
  EXPECT_THROW(run_scenario(s, Record::full_rate), ResourceError);
  try {
    run_scenario(s, Record::full_rate);
  } catch (const ResourceError& e) {
    EXPECT_NE(std::string(e.what()).find("--no-log"), std::string::npos) << e.what();
  }
}

TEST(Outputs, AtomicDirectoryRefusesWhatIsNotOurs) {
  const fs::path root = quadtrack::test_tmp() / "quadtrack_refusal";
  fs::remove_all(root);
  fs::create_directories(root / "mine");
  EXPECT_EQ(refusal_to_replace(root / "absent"), "");
  EXPECT_EQ(refusal_to_replace(root / "mine"), "");  // empty
  std::ofstream(root / "mine" / "paper.tex") << "x";
  EXPECT_NE(refusal_to_replace(root / "mine").find("paper.tex"), std::string::npos);
  EXPECT_THROW(AtomicDirectory(root / "mine", "test"), OutputError);
  EXPECT_THROW(AtomicDirectory(fs::path("/"), "test"), OutputError);
  {
    AtomicDirectory d(root / "ours", "test");
    d.manifest()["note"] = "a test";
    d.commit();
  }
  EXPECT_EQ(read_manifest(root / "ours")["note"], "a test");
  EXPECT_EQ(refusal_to_replace(root / "ours"), "");
  fs::remove_all(root);
}

TEST(Process, ArgumentsReachTheChildAsTheyAreWithNoShell) {
  std::string out;
  const int code = run_process({"printf", "%s|", "a b", "'$(touch PWNED)'", "x;y", ""}, {.output = &out});
  EXPECT_EQ(code, 0);
  EXPECT_EQ(out, "a b|'$(touch PWNED)'|x;y||");
  EXPECT_FALSE(fs::exists("PWNED"));
  EXPECT_EQ(run_process({"/nonexistent/program"}, {.quiet = true}), 127);
  EXPECT_EQ(run_process({"false"}), 1);
}

}  // namespace
}  // namespace quadtrack
