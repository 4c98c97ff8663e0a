// `quadtrack merge` refuses what no run can produce, though the shard's manifest hashes agree with it (a
// forger recomputes them): negative integrals, an RMSE that is not sqrt(ISE / T) over the shard's scored
// window, an IAE beyond T·RMSE, metrics for a sample that was not flown, status reasons a sweep does not
// write; shards of another build unless --allow-other-build; a forged shard count before any allocation.
// Run against the built binary.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sstream>

#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "io/outputs.hpp"

namespace fs = std::filesystem;
using namespace quadtrack::cli_test;

namespace {

struct Shards {
  fs::path root, s1, s2;
};

/// Two shards of a 6-sample campaign of 2 s flights, made once for every test here.
const Shards& shards() {
  static const Shards s = [] {
    Shards r;
    r.root = scratch_dir("quadtrack_forgery_", "shards");
    r.s1 = r.root / "s1";
    r.s2 = r.root / "s2";
    for (const auto& [k, dir] : {std::pair{"1/2", r.s1}, {"2/2", r.s2}}) {
      const Result res = q({"sweep", kScenarios + "circle_uncertainty.yaml", "--samples", "6", "--set", "duration_s=2",
                            "--threads", "2", "--no-figures", "--shard", k, "--out", dir.string()});
      EXPECT_EQ(res.code, 0) << res.output;
    }
    return r;
  }();
  return s;
}

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream ss(line);
  for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
  if (!line.empty() && line.back() == ',') f.emplace_back();
  return f;
}

std::string join(const std::vector<std::string>& f) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) s += (i ? "," : "") + f[i];
  return s;
}

/// runs.csv as header and rows of fields (the quoted reasons of invalid_config rows are split at their
/// commas and joined again unchanged: only the columns before them are edited).
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& name) const {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  }
  std::vector<std::string>& row_of_status(const std::string& status) {
    for (auto& r : rows)
      if (r[col("status")] == status) return r;
    ADD_FAILURE() << "no " << status << " row";
    return rows.front();
  }
};

Csv read_csv(const fs::path& f) {
  std::istringstream in(read(f));
  Csv c;
  std::string line;
  std::getline(in, line);
  c.header = split(line);
  while (std::getline(in, line))
    if (!line.empty()) c.rows.push_back(split(line));
  return c;
}

/// A copy of shard 2 with runs.csv edited by `edit` and its manifest rehashed to agree, as a forger would.
fs::path forged(const std::string& name, const std::function<void(Csv&)>& edit) {
  const fs::path d = shards().root / name;
  fs::remove_all(d);
  fs::copy(shards().s2, d, fs::copy_options::recursive);
  Csv c = read_csv(d / "runs.csv");
  edit(c);
  std::string text = join(c.header) + "\n";
  for (const auto& r : c.rows) text += join(r) + "\n";
  write(d / "runs.csv", text);
  nlohmann::json m = nlohmann::json::parse(read(d / "quadtrack.json"));
  m["files"]["runs.csv"] = quadtrack::fnv1a64_hex(text);
  write(d / "quadtrack.json", m.dump(2));
  return d;
}

std::string scaled(const std::string& v, double f) {
  std::ostringstream os;
  os.precision(17);
  os << std::strtod(v.c_str(), nullptr) * f;
  return os.str();
}

Result merge(const std::vector<fs::path>& dirs, const std::string& out, std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"merge"};
  for (const fs::path& d : dirs) a.push_back(d.string());
  a.insert(a.end(), {"--out", (shards().root / out).string()});
  a.insert(a.end(), extra.begin(), extra.end());
  return q(a);
}

}  // namespace

TEST(MergeForgery, RowsNoRunCanProduceAreRefusedNamingShardSampleColumnAndValue) {
  struct Case {
    const char* name;
    std::function<void(Csv&)> edit;
    std::string message;  // empty: a consistent row, merged
  };
  const auto negate = [](const char* column) {
    return [column](Csv& c) {
      auto& r = c.row_of_status("ok");
      r[c.col(column)] = "-" + r[c.col(column)];
    };
  };
  const std::vector<std::string> states{"x", "y", "z", "phi", "theta", "psi"};
  const auto scale_rmse = [&](double f) {
    return [&, f](Csv& c) {
      auto& r = c.row_of_status("ok");
      for (const std::string& s : states) r[c.col("rmse_" + s)] = scaled(r[c.col("rmse_" + s)], f);
    };
  };
  // The ok row relabelled diverged, its integrals scaled by f (its RMSEs kept): scored over f·2 s.
  const auto as_diverged = [&](double f) {
    return [&, f](Csv& c) {
      auto& r = c.row_of_status("ok");
      r[c.col("status")] = "diverged";
      r[c.col("settled")] = "0";
      r.back() = "position error exceeded 1 m";
      for (const std::string& s : states)
        for (const char* m : {"ise_", "iae_"}) r[c.col(m + s)] = scaled(r[c.col(m + s)], f);
    };
  };
  const std::vector<Case> cases{
      {"negative_ise", negate("ise_x"), "ise_x is -"},
      {"negative_iae", negate("iae_y"), "iae_y is -"},
      {"negative_rmse", negate("rmse_z"), "rmse_z is -"},
      // One column's RMSE 1 % off: its T = ISE/RMSE² disagrees with the other columns'.
      {"one_rmse_off", [](Csv& c) { auto& r = c.row_of_status("ok"); r[c.col("rmse_y")] = scaled(r[c.col("rmse_y")], 1.01); },
       "give a scored window of"},
      // Every RMSE 10 % higher: one T for all, but 1/1.21 of the 2 s an ok run is scored over.
      {"every_rmse_off", scale_rmse(1.1), "but a run that ended ok was scored over sweep.yaml's 2 s"},
      {"rmse_a_hair_off", scale_rmse(1 + 1e-9), "but a run that ended ok was scored over"},
      {"iae_beyond_t_rmse", [](Csv& c) { auto& r = c.row_of_status("ok"); r[c.col("iae_x")] = "10"; }, "iae_x is 10, more than T·RMSE"},
      {"metrics_not_flown",
       [](Csv& c) { auto& r = c.row_of_status("invalid_config"); r[c.col("ise_x")] = "0.5"; },
       "ise_x: '0.5' for a sample that was not flown"},
      {"ok_with_reason", [](Csv& c) { c.row_of_status("ok").back() = "fine"; }, "status_reason is 'fine' for a run that ended ok"},
      {"failed_without_reason", [&](Csv& c) { as_diverged(1.0)(c); c.row_of_status("diverged").back() = ""; },
       "status_reason is empty for a run that ended diverged"},
      // A diverged run is scored until it diverged: 2 s / 4 = 0.5 s is possible, 2 s × 4 is not.
      {"diverged_window_too_long", as_diverged(4.0), "gives a scored window of 8"},
      {"diverged_window_shorter", as_diverged(0.25), ""},
  };
  for (const Case& c : cases) {
    const fs::path d = forged(c.name, c.edit);
    const Result r = merge({shards().s1, d}, std::string("out_") + c.name);
    if (c.message.empty()) {
      EXPECT_EQ(r.code, 0) << c.name << "\n" << r.output;
      continue;
    }
    EXPECT_EQ(r.code, 2) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find(d.string()), std::string::npos) << c.name << "\n" << r.output;
    EXPECT_NE(r.output.find("sample "), std::string::npos) << c.name << "\n" << r.output;
    EXPECT_EQ(r.output.find("internal error"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(shards().root / (std::string("out_") + c.name))) << c.name;
  }
  // The untouched shards merge.
  const Result ok = merge({shards().s1, shards().s2}, "out_untouched");
  EXPECT_EQ(ok.code, 0) << ok.output;
}

namespace {

fs::path other_build(const fs::path& from, const std::string& name) {
  const fs::path d = shards().root / name;
  fs::remove_all(d);
  fs::copy(from, d, fs::copy_options::recursive);
  nlohmann::json m = nlohmann::json::parse(read(d / "quadtrack.json"));
  m["quadtrack"]["build_commit"] = "0123456789ab";  // quadtrack.json is not among the hashed files
  write(d / "quadtrack.json", m.dump(2));
  return d;
}

}  // namespace

TEST(MergeForgery, ShardsOfAnotherBuildNeedTheFlagAndAreListed) {
  const fs::path o1 = other_build(shards().s1, "other1"), o2 = other_build(shards().s2, "other2");
  // Both shards of the other build agree with each other: only this build's own identity tells.
  for (const std::vector<fs::path>& dirs : {std::vector<fs::path>{o1, o2}, {shards().s1, o2}}) {
    const Result r = merge(dirs, "out_other");
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("0123456789ab"), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("--allow-other-build"), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(shards().root / "out_other"));
  }
  const Result r = merge({shards().s1, o2}, "out_mixed", {"--allow-other-build"});
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json m = nlohmann::json::parse(read(shards().root / "out_mixed" / "quadtrack.json"));
  const nlohmann::json& builds = m["sweep"]["builds"];
  ASSERT_TRUE(builds.is_array()) << m.dump(2);
  ASSERT_EQ(builds.size(), 2u) << builds.dump();
  EXPECT_EQ(builds[0], m["quadtrack"]);  // shard 1 is this build's
  EXPECT_EQ(builds[1]["build_commit"], "0123456789ab");
  // This build's shards alone: one build listed.
  ASSERT_EQ(merge({shards().s1, shards().s2}, "out_same").code, 0);
  const nlohmann::json same = nlohmann::json::parse(read(shards().root / "out_same" / "quadtrack.json"));
  EXPECT_EQ(same["sweep"]["builds"], nlohmann::json::array({same["quadtrack"]}));
}

TEST(MergeForgery, AForgedShardCountIsRefusedBeforeAnythingIsAllocated) {
  const fs::path d = shards().root / "huge";
  fs::remove_all(d);
  fs::copy(shards().s1, d, fs::copy_options::recursive);
  nlohmann::json m = nlohmann::json::parse(read(d / "quadtrack.json"));
  m["sweep"]["shard"] = {1, 1000000000};
  write(d / "quadtrack.json", m.dump(2));
  // Under 1 GB of address space: a vector of 10^9 strings (32 GB) would be bad_alloc, an internal error.
  const std::string cmd = "ulimit -v 1000000 && exec '" + std::string(QUADTRACK_BIN) + "' merge '" + d.string() + "' '" +
                          shards().s2.string() + "' '" + shards().s1.string() + "' --out '" +
                          (shards().root / "out_huge").string() + "'";
  Result r;
  r.code = quadtrack::run_process({"bash", "-c", cmd}, {.output = &r.output});
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("shard 1/1000000000: only 3 shard directories were given"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(d.string()), std::string::npos) << r.output;
}

namespace {

// A shard's manifest whose own fields no committed sweep writes: "complete" other than true (missing,
// false, the text "false", null), or a build that is not two strings, which --allow-other-build would
// otherwise copy into the merged `builds` as it is.
TEST(MergeForgery, AManifestThatNoCommittedSweepWritesIsRefused) {
  const std::vector<std::pair<std::string, std::function<void(nlohmann::json&)>>> cases = {
      {"complete", [](nlohmann::json& m) { m.erase("complete"); }},
      {"complete", [](nlohmann::json& m) { m["complete"] = false; }},
      {"complete", [](nlohmann::json& m) { m["complete"] = "false"; }},
      {"complete", [](nlohmann::json& m) { m["complete"] = nullptr; }},
      {"build_commit", [](nlohmann::json& m) { m["quadtrack"]["build_commit"] = 12; }},
      {"build_commit", [](nlohmann::json& m) { m["quadtrack"].erase("build_commit"); }},
      {"build_commit", [](nlohmann::json& m) { m["quadtrack"]["version"] = nullptr; }},
  };
  int i = 0;
  for (const auto& [word, edit] : cases) {
    const fs::path d = shards().root / ("manifest_" + std::to_string(i++));
    fs::remove_all(d);
    fs::copy(shards().s2, d, fs::copy_options::recursive);
    nlohmann::json m = nlohmann::json::parse(read(d / "quadtrack.json"));
    edit(m);
    write(d / "quadtrack.json", m.dump(2));
    const Result r = merge({shards().s1, d}, "out_manifest", {"--allow-other-build"});
    EXPECT_EQ(r.code, 2) << m.dump() << "\n" << r.output;
    EXPECT_NE(r.output.find(word), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(shards().root / "out_manifest"));
  }
}

}  // namespace
