// The command-line contract (docs/cli.md), run against the built binary.
#include <map>

#include <gtest/gtest.h>

#include <set>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <ostream>

#include <nlohmann/json.hpp>

#include "scratch.hpp"
#include "io/process.hpp"

#include "experiments/report_data.hpp"

#include "io/scenario_loader.hpp"
#include "io/campaign_files.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string output;  // stdout and stderr together
};

Result run(const std::string& args) {
  const std::string cmd = std::string(QUADTRACK_BIN) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (std::size_t n = fread(buf.data(), 1, buf.size(), p)) out.append(buf.data(), n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

fs::path scratch(const std::string& name) {
  const fs::path p = quadtrack::test_tmp() / ("quadtrack_cli_" + name);
  fs::remove_all(p);
  return p;
}

std::string read(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

TEST(Cli, HelpForEveryCommand) {
  for (const char* c : {"", "run", "validate", "reproduce", "tune-baseline", "gains", "design", "l2gain", "compare", "sweep", "merge", "controllers", "presets", "sensitivity", "view", "animate", "campaign slurm"}) {
    const Result r = run(std::string(c) + " --help");
    EXPECT_EQ(r.code, 0) << c;
    EXPECT_NE(r.output.find("--"), std::string::npos) << c;
  }
  EXPECT_NE(run("run --help").output.find("--set"), std::string::npos);
}

TEST(Cli, EveryShippedScenarioRunsAndWritesTheContractFiles) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kScenarios)) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    const fs::path out = scratch("run_" + e.path().stem().string());
    const Result r = run("run " + e.path().string() + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << e.path() << "\n" << r.output;
    const std::string csv = read(out / "trajectory.csv");
    const std::string header = csv.substr(0, csv.find('\n'));
    for (const char* col : {"t", "x", "psi", "vx", "psi_dot", "x_ref", "psi_ref", "U1_cmd", "tau_psi_cmd", "U1",
                            "tau_phi", "tau_psi", "dist_fx", "dist_mz"}) {
      EXPECT_NE(("," + header + ",").find("," + std::string(col) + ","), std::string::npos) << col;
    }
    const nlohmann::json m = nlohmann::json::parse(read(out / "metrics.json"));
    for (const char* k : {"scenario", "controller", "status", "status_reason", "duration_s", "ise", "iae", "rmse",
                          "max_abs_error", "plant", "wall_time_s"})
      EXPECT_TRUE(m.contains(k)) << k;
    EXPECT_EQ(m["status"], "ok") << e.path();
    EXPECT_EQ(m["plant"]["inertia_kgm2"].size(), 3u);
    // One row per log step (100 Hz default) plus the header.
    const double duration = m["duration_s"];
    const long rows = std::count(csv.begin(), csv.end(), '\n') - 1;
    EXPECT_EQ(rows, std::lround(duration * 100) + 1) << e.path();
    // The resolved scenario runs again.
    EXPECT_NO_THROW(quadtrack::load_scenario((out / "scenario.yaml").string()));
    fs::remove_all(out);
  }
  EXPECT_GE(n, 3);
}

TEST(Cli, SetOverridesReachTheRunAndTheResolvedScenario) {
  const fs::path out = scratch("set");
  const Result r = run("run " + kScenarios + "paper_helix.yaml --out " + out.string() +
                       " --set duration_s=2 --set controller.inner.omega3=0 --set plant.mass_scale=1.2");
  ASSERT_EQ(r.code, 0) << r.output;
  const quadtrack::Scenario s = quadtrack::load_scenario((out / "scenario.yaml").string());
  EXPECT_EQ(s.inner.weights.omega3, 0.0);
  EXPECT_EQ(s.plant.mass_scale, 1.2);
  const nlohmann::json m = nlohmann::json::parse(read(out / "metrics.json"));
  EXPECT_NEAR(m["plant"]["mass_kg"].get<double>(), 1.2 * 0.74, 1e-12);
  fs::remove_all(out);
}

TEST(Cli, BadInputExitsTwoWithAMessageAndWritesNothing) {
  const fs::path dir = scratch("bad");
  fs::create_directories(dir);
  const fs::path bad = dir / "bad.yaml";
  std::ofstream(bad) << "name: bad\nreference: {type: hover}\nvehicle:\n  mass_kg: -0.5\n";
  const fs::path out = dir / "out";
  Result r = run("run " + bad.string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("bad.yaml:4:"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("vehicle.mass_kg"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));

  r = run("validate " + bad.string());
  EXPECT_EQ(r.code, 2);
  r = run("run " + (dir / "missing.yaml").string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("cannot open"), std::string::npos);
  r = run("run " + kScenarios + "paper_helix.yaml --out " + out.string() + " --set controller.outer.horizon_N2=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.output.find("--set controller.outer.horizon_N2"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
  r = run("frobnicate");
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(run("validate " + kScenarios + "paper_helix.yaml").code, 0);
  fs::remove_all(dir);
}

TEST(Cli, ReproduceWritesBothHelixRunsFiguresAndResults) {
  const fs::path out = scratch("reproduce");
  const fs::path docs = scratch("reproduce_docs");
  const Result r = run("reproduce --out " + out.string() + " --docs " + docs.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* run_name : {"paper_helix", "paper_helix_no_integral", "paper_circle_nominal", "paper_circle_plus40",
                               "paper_circle_minus40", "paper_circle_baseline_nominal", "paper_circle_baseline_plus40",
                               "paper_circle_baseline_minus40"}) {
    EXPECT_TRUE(fs::exists(out / run_name / "trajectory.csv"));
    EXPECT_TRUE(fs::exists(out / run_name / "metrics.json"));
  }
  for (const char* exp : {"helix_", "circle_"}) {
    for (const char* fig : {"path3d", "positions", "position_errors", "angles", "angle_errors", "inputs"}) {
      EXPECT_TRUE(fs::exists(out / "figures" / (std::string(exp) + fig + ".png"))) << fig << "\n" << r.output;
      EXPECT_TRUE(fs::exists(docs / "figures" / (std::string(exp) + fig + ".png"))) << fig;
    }
  }
  const std::string table2 = read(out / "table2.md");
  for (const char* state : {"| x |", "| y |", "| z |", "| phi |", "| theta |", "| psi |"})
    EXPECT_NE(table2.find(state), std::string::npos) << state;
  EXPECT_NE(table2.find("14.3968"), std::string::npos);  // the paper's column is there
  // 16 vertices × 2 controllers plus the header.
  const std::string vertices = read(out / "vertices.csv");
  // Header and both controllers at each vertex whose plant is valid, as in sweep: 10 of 16 (Izz at 1.4
  // with Ixx or Iyy at 0.6 gives an inertia no rigid body has).
  EXPECT_EQ(std::count(vertices.begin(), vertices.end(), '\n'), 1 + 2 * 10);
  const std::string md = read(docs / "RESULTS.md");
  EXPECT_EQ(md, read(out / "RESULTS.md"));
  EXPECT_NE(md.find("Against the paper's text"), std::string::npos);
  EXPECT_NE(md.find("### Table 2"), std::string::npos);
  EXPECT_EQ(md.find("_Figures were not drawn"), std::string::npos);
  // One pipeline: the page is the template of report.json. Each verdict's data and threshold are in the
  // JSON, and the page prints the threshold the verdict used (the C++ constant, not a copy).
  const nlohmann::json report = nlohmann::json::parse(read(out / "report.json"));
  EXPECT_EQ(report["helix"]["thresholds"]["settled_z_m"].get<double>(), quadtrack::HelixThresholds::settled_z_m);
  EXPECT_EQ(report["circle"]["ratio_band"].get<double>(), quadtrack::kTable2RatioBand);
  EXPECT_TRUE(report["helix"]["claims"]["tracking"]["agrees"].is_boolean());
  // Each claim's margin (so that a near miss shows by how much) has the sign of its verdict, and (b)'s
  // is the x, y error's distance below the 1 cm threshold it is judged on.
  for (const char* c : {"tracking", "xy_integral", "z_offset", "angle_offsets", "compensation"}) {
    const nlohmann::json& claim = report["helix"]["claims"][c];
    EXPECT_EQ(claim["margin"].get<double>() > 0, claim["agrees"].get<bool>()) << c << ": " << claim.dump();
  }
  const nlohmann::json& xy = report["helix"]["claims"]["xy_integral"];
  EXPECT_NEAR(xy["margin"].get<double>(), 1 - xy["xy_max"].get<double>() / quadtrack::HelixThresholds::final_xy_m, 1e-12);
  EXPECT_NE(md.find("settled errors below 0.005 m in z"), std::string::npos);
  EXPECT_NE(md.find("within 1 ± 0.05 (`kTable2RatioBand`)"), std::string::npos);
  fs::remove_all(out);
  fs::remove_all(docs);
}

TEST(Cli, PageRendererRefusesDataThatLacksAKeyAndWritesNothing) {
  // StrictUndefined: a key the template needs but the data lacks is an error naming it, never an empty
  // cell; OUT is not created (written only after a complete render).
  const fs::path dir = quadtrack::test_tmp() / "quadtrack_render_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  { std::ofstream(dir / "data.json") << R"({"tunings": [], "scenarios": [], "controllers": []})"; }
  std::string output;
  const int rc = quadtrack::run_process({"/usr/bin/python3", QUADTRACK_SOURCE_DIR "/tools/render_page.py",
                              QUADTRACK_SOURCE_DIR "/tools/templates/compare.md.j2", (dir / "data.json").string(),
                              (dir / "compare.md").string()},
                             {.output = &output});
  EXPECT_EQ(rc, 2) << output;
  EXPECT_NE(output.find("lacks a key that " QUADTRACK_SOURCE_DIR "/tools/templates/compare.md.j2 uses: 'wins' is undefined"), std::string::npos) << output;
  EXPECT_FALSE(fs::exists(dir / "compare.md"));
  fs::remove_all(dir);
}

TEST(Cli, GainsPrintsTheFieldControllersRuleGains) {
  // The cascade on the rotor plant: every loop's gains from the rule, its D term designed against the
  // 20 ms motors, and stable design-model poles.
  const Result r = run("gains " + kScenarios + "hover_rotors.yaml --set controller.type=cascade_pid --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["controller"], "cascade_pid");
  EXPECT_NEAR(j["loops"]["rate"]["design_lag_s"].get<double>(), 0.0205, 1e-12);
  EXPECT_GT(j["loops"]["rate"]["K_d"].get<double>(), 0.0);
  EXPECT_EQ(j["loops"]["velocity_z"]["K_d"].get<double>(), 0.0);
  for (const char* loop : {"velocity_xy", "velocity_z", "rate"})
    for (const auto& p : j["loops"][loop]["poles"]) EXPECT_LT(p[0].get<double>(), 0.0) << loop;
  const Result se3 = run("gains " + kScenarios + "paper_circle.yaml --set controller.type=geometric_se3 "
                         "--set controller.geometric_se3.attitude_bandwidth_radps=10 --json");
  ASSERT_EQ(se3.code, 0) << se3.output;
  const nlohmann::json k = nlohmann::json::parse(se3.output);
  EXPECT_DOUBLE_EQ(k["k_R"].get<double>(), 100.0);  // ω_a²
  EXPECT_DOUBLE_EQ(k["k_Omega"].get<double>(), 20.0);  // 2 ω_a
}

TEST(Cli, GainsPrintsTheHoverTableOfImplementationNotes3) {
  const Result r = run("gains " + kScenarios + "paper_helix.yaml --json");
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  EXPECT_NEAR(j["channels"]["phi"]["K_D"].get<double>(), 144.0, 0.05);
  EXPECT_NEAR(j["channels"]["phi"]["K_P"].get<double>(), 3741.5, 0.05);
  EXPECT_NEAR(j["channels"]["psi"]["K_I"].get<double>(), 4761.9, 0.05);
  EXPECT_NEAR(j["channels"]["z"]["K_P"].get<double>(), 109.7, 0.05);
  EXPECT_NEAR(j["channels"]["z"]["poles"][2][0].get<double>(), -0.60, 0.005);
  EXPECT_EQ(j["T"].size(), 4u);
  EXPECT_EQ(j["T"][0].size(), 12u);
  EXPECT_EQ(j["gamma"].get<double>(), 3.0);
  EXPECT_EQ(j["theorem"], "all conditions of the Theorem hold");
  // The ω3 = 0 ablation runs but is reported as outside the Theorem.
  const nlohmann::json a = nlohmann::json::parse(run("gains " + kScenarios + "paper_helix_no_integral.yaml --json").output);
  EXPECT_NE(a["theorem"].get<std::string>().find("outside the Theorem"), std::string::npos);
  EXPECT_EQ(a["channels"]["phi"]["K_I"].get<double>(), 0.0);
}

// `design --write` writes a scenario that loads and whose weights `gains` reports as the Theorem's; the
// designed demand is within the authority (margin >= 1) where the paper's weights exceed it; a controller
// without weights and a bad envelope are refused with exit code 2.
TEST(Cli, DesignWritesAScenarioWithinTheAuthority) {
  const fs::path dir = scratch("design");
  fs::create_directories(dir);
  const std::string out = (dir / "designed.yaml").string();
  const Result r = run("design " + kScenarios + "rotor_helix.yaml --json --write " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);
  for (const char* ch : {"z", "phi", "theta", "psi"}) {
    // 1e-6: the bisection's stopping width.
    EXPECT_GE(j["channels"][ch]["design"]["margin"].get<double>(), 1.0 - 1e-6) << ch;
    EXPECT_LT(j["channels"][ch]["input"]["margin"].get<double>(), 1.0) << ch;
  }
  const Result g = run("gains " + out + " --json");
  ASSERT_EQ(g.code, 0) << g.output;
  EXPECT_EQ(nlohmann::json::parse(g.output)["theorem"], "all conditions of the Theorem hold");
  EXPECT_NE(read(out).find("channel_weights"), std::string::npos);
  const Result pid = run("design " + kScenarios + "rotor_helix.yaml --set controller.type=cascade_pid");
  EXPECT_EQ(pid.code, 2);
  EXPECT_NE(pid.output.find("cascade_pid"), std::string::npos) << pid.output;
  const Result env = run("design " + kScenarios + "rotor_helix.yaml --envelope 0.5 0 0.3 3");
  EXPECT_EQ(env.code, 2) << env.output;
  // --write never replaces the input scenario or a directory.
  const std::string input = (dir / "input.yaml").string();
  fs::copy_file(kScenarios + "rotor_helix.yaml", input);
  const std::string before = read(input);
  const Result self = run("design " + input + " --write " + input);
  EXPECT_EQ(self.code, 2) << self.output;
  EXPECT_EQ(read(input), before);
  EXPECT_EQ(run("design " + input + " --write " + dir.string()).code, 2);
}

TEST(Cli, GeneralWeightsInAScenarioAreSynthesisedOrRejected) {
  const fs::path dir = scratch("weights");
  fs::create_directories(dir);
  auto matrix = [](int rows, int cols, auto entry) {
    std::ostringstream os;
    os << "[";
    for (int i = 0; i < rows; ++i) {
      os << (i ? ", [" : "[");
      for (int j = 0; j < cols; ++j) os << (j ? ", " : "") << entry(i, j);
      os << "]";
    }
    return os.str() + "]";
  };
  // The eq. 28 weights written out in general form must give the paper's gains.
  const std::string Q = matrix(12, 12, [](int i, int j) { return i != j ? 0.0 : i < 4 ? 0.01 : i < 8 ? 9.0 : 81.0; });
  const std::string S = matrix(12, 4, [](int, int) { return 0.0; });
  const std::string R = matrix(4, 4, [](int i, int j) { return i == j ? 2.25 : 0.0; });
  std::ofstream(dir / "w.yaml") << "name: w\nreference: {type: hover}\ncontroller:\n  inner:\n    weights: {Q: " << Q
                                << ", S: " << S << ", R: " << R << ", gamma: 3}\n";
  const Result r = run("gains " + (dir / "w.yaml").string() + " --json");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NEAR(nlohmann::json::parse(r.output)["channels"]["phi"]["K_P"].get<double>(), 3741.5, 0.05);
  EXPECT_EQ(run("run " + (dir / "w.yaml").string() + " --out " + (dir / "out").string() + " --set duration_s=1").code, 0);
  // γ below √σmax(R): rejected at load with the key and the failed condition.
  std::ofstream(dir / "bad.yaml") << "name: w\nreference: {type: hover}\ncontroller:\n  inner:\n    weights: {Q: " << Q
                                  << ", S: " << S << ", R: " << R << ", gamma: 1.2}\n";
  const Result b = run("validate " + (dir / "bad.yaml").string());
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.output.find("controller.inner.weights"), std::string::npos) << b.output;
  EXPECT_NE(b.output.find("gamma > sqrt(sigma_max(R))"), std::string::npos) << b.output;
  fs::remove_all(dir);
}

TEST(Cli, L2gainWritesItsTableAndHinfMd) {
  const fs::path out = scratch("l2"), docs = scratch("l2docs");
  const Result r = run("l2gain " + kScenarios + "paper_helix.yaml --out " + out.string() + " --docs " + docs.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = read(out / "l2gain.csv");
  for (const char* f : {",step,", ",sine,", ",random,", ",worst-case,"}) EXPECT_NE(csv.find(f), std::string::npos) << f;
  for (const char* s : {"\na,", "\na',", "\nb,"}) EXPECT_NE(csv.find(s), std::string::npos) << s;
  const std::string md = read(docs / "HINF.md");
  EXPECT_EQ(md.find("<!-- L2GAIN -->"), std::string::npos);
  EXPECT_NE(md.find("worst measured gain"), std::string::npos);
  EXPECT_TRUE(fs::exists(docs / "figures" / "l2gain.png"));
  fs::remove_all(out);
  fs::remove_all(docs);
}

// The study's shipped row is Table 2's +40 % row as two plain `quadtrack run`s give it, and its
// "independent re-implementation" row is the command SENSITIVITY.md prints, by overrides alone.
TEST(Cli, SensitivityRowsAreWhatPlainRunsGive) {
  const fs::path out = scratch("sensitivity"), docs = scratch("sensitivity_docs");
  const Result r = run("sensitivity " + kScenarios + "paper_circle.yaml " + kScenarios + "paper_circle_baseline.yaml --no-figures --out " +
                       out.string() + " --docs " + docs.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(read(out / "sensitivity.json"));
  auto ise = [&](const std::string& args) {
    const fs::path d = scratch("sensitivity_run");
    const Result rr = run("run " + args + " --no-log --out " + d.string());
    EXPECT_EQ(rr.code, 0) << rr.output;
    const nlohmann::json m = nlohmann::json::parse(read(d / "metrics.json"));
    fs::remove_all(d);
    return m["ise"];
  };
  const nlohmann::json p = ise(kScenarios + "paper_circle.yaml"), b = ise(kScenarios + "paper_circle_baseline.yaml");
  const char* names[] = {"x", "y", "z", "phi", "theta", "psi"};
  for (int i = 0; i < 6; ++i) {
    // metrics.json prints 17 significant digits, so the ratio agrees to a few ulps.
    const double want = b[names[i]].get<double>() / p[names[i]].get<double>();
    EXPECT_NEAR(j["shipped"]["ratio"][i].get<double>(), want, 1e-14 * want) << names[i];
  }
  std::string args = kScenarios + "paper_helix.yaml";
  for (const auto& k : j["independent"]["sets"]["helix"]) args += " --set '" + k.get<std::string>() + "'";
  const nlohmann::json h = ise(args);
  for (int i = 0; i < 6; ++i)
    EXPECT_NEAR(j["independent"]["result"]["helix_ise"][i].get<double>(), h[names[i]].get<double>(),
                1e-14 * h[names[i]].get<double>()) << names[i];
  // Like for like: a pair that flies exactly one of its switches is marked as that switch, and
  // scored against the same setpoints (H1+H2, or the prefilter off for both, H8) the baseline's φ and θ
  // are no longer 2-3 times the proposed controller's (1.5: well below the paper's 2.03 and 2.83, well
  // above the 0.09-1.0 measured).
  std::map<std::string, nlohmann::json> hyp;
  for (const auto& h : j["hypotheses"]) hyp[h["id"].get<std::string>()] = h;
  EXPECT_EQ(hyp.at("H2+H7").value("same_as", ""), "H2");
  EXPECT_EQ(hyp.at("H2+H8").value("same_as", ""), "H8");
  EXPECT_FALSE(hyp.at("H2+H4").contains("same_as"));
  for (const char* id : {"H1+H2", "H8"})
    for (int i : {3, 4}) EXPECT_LT(hyp.at(id)["result"]["ratio"][i].get<double>(), 1.5) << id << " " << names[i];
  const std::string md = read(docs / "SENSITIVITY.md");
  EXPECT_NE(md.find("## What might explain the paper's 2–3× in φ and θ"), std::string::npos);
  EXPECT_NE(md.find("**Like for like.**"), std::string::npos);
  EXPECT_NE(md.find("--set 'plant.cross_inertia_kgm2={xy: 0, xz: 0, yz: 0}'"), std::string::npos);
  fs::remove_all(out);
  fs::remove_all(docs);
}

TEST(Cli, CompareRunsEveryControllerOnEveryScenario) {
  const fs::path out = scratch("compare");
  const Result r = run("compare " + kScenarios + "hover_steps.yaml " + kScenarios + "lemniscate.yaml --no-tune --no-figures --out " +
                       out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = read(out / "compare.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * 4);
  for (const char* c : {"underactuated_hinf", "fully_actuated_hinf_mpcxyz", "cascade_pid", "geometric_se3"})
    EXPECT_NE(csv.find(c), std::string::npos) << c;
  const std::string md = read(out / "compare.md");
  EXPECT_NE(md.find("**"), std::string::npos);
  EXPECT_NE(md.find("Who wins where"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "runs" / "hover_steps__cascade_pid" / "trajectory.csv"));
  EXPECT_EQ(run("compare " + kScenarios + "hover_steps.yaml --controllers pid_of_my_dreams --out " + out.string()).code, 2);
  fs::remove_all(out);
}

TEST(Cli, CompareRefusesAControllerItsFileCannotBuildNamingTheFileBeforeAnyRun) {
  // GIVEN a scenario that gives an outer loop the firmware core does not fly, compared against the float32 core
  const fs::path out = scratch("compare_refused");
  const Result r = run("compare " + kScenarios + "rotorpy_minsnap.yaml --no-tune --no-figures --no-vertices "
                       "--set controller.outer.attitude_update=inner_feedforward "
                       "--controllers underactuated_hinf,underactuated_hinf_f32 --out " + out.string());
  // THEN it is refused as bad input (exit 2), naming the file, the controller and the key, and nothing is written
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("rotorpy_minsnap.yaml: --controllers underactuated_hinf_f32: the controller cannot be built"),
            std::string::npos) << r.output;
  EXPECT_NE(r.output.find("controller.outer.attitude_update = inner_feedforward"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(Cli, CompareFliesTheVerticesOfAScenariosUncertaintySet) {
  // circle_uncertainty has a 4-parameter box: the scenario as written plus 2^4 vertices, per controller,
  // of which the 6 whose inertia no rigid body has are not flown (as sweep does not fly them).
  const fs::path out = scratch("compare_vertices");
  const std::string base = "compare " + kScenarios + "circle_uncertainty.yaml --set duration_s=2 --controllers "
                           "underactuated_hinf,cascade_pid --no-tune --no-figures --out " + out.string();
  const Result r = run(base);
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string csv = read(out / "compare.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 11 * 2);
  EXPECT_NE(csv.find("circle_uncertainty,vertex_15,mass=1.4;Ixx=1.4;Iyy=1.4;Izz=1.4,cascade_pid,ok"), std::string::npos) << csv;
  EXPECT_NE(csv.find("circle_uncertainty,vertex_00,mass=0.6;Ixx=0.6;Iyy=0.6;Izz=0.6,underactuated_hinf,ok"), std::string::npos);
  const std::string md = read(out / "compare.md");
  EXPECT_NE(md.find("Over the 10 vertices"), std::string::npos) << md;
  EXPECT_NE(md.find("6 more are not flown"), std::string::npos) << md;
  EXPECT_EQ(csv.find("vertex_08"), std::string::npos) << csv;  // mass, Ixx, Iyy 0.6 and Izz 1.4: no rigid body
  EXPECT_NE(md.find("| circle_uncertainty (worst vertex) |"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "runs" / "circle_uncertainty__vertex_15__cascade_pid" / "trajectory.csv"));
  // --no-vertices flies the scenario only as written.
  ASSERT_EQ(run(base + " --no-vertices").code, 0);
  const std::string csv2 = read(out / "compare.csv");
  EXPECT_EQ(std::count(csv2.begin(), csv2.end(), '\n'), 1 + 2);
  EXPECT_EQ(read(out / "compare.md").find("vertices"), std::string::npos);
  fs::remove_all(out);
}

TEST(Cli, ShardedSweepMergesIntoExactlyTheUnshardedOutputs) {
  const fs::path root = scratch("sweep");
  const std::string base = "sweep " + kScenarios + "circle_uncertainty.yaml --set duration_s=2 --samples 9 --no-figures";
  ASSERT_EQ(run(base + " --threads 2 --out " + (root / "all").string()).code, 0);
  ASSERT_EQ(run(base + " --threads 1 --shard 1/2 --out " + (root / "s1").string()).code, 0);
  ASSERT_EQ(run(base + " --threads 1 --shard 2/2 --out " + (root / "s2").string()).code, 0);
  const Result m = run("merge " + (root / "s2").string() + " " + (root / "s1").string() + " --out " + (root / "merged").string());
  ASSERT_EQ(m.code, 0) << m.output;
  EXPECT_EQ(read(root / "merged" / "runs.csv"), read(root / "all" / "runs.csv"));
  EXPECT_EQ(read(root / "merged" / "summary.json"), read(root / "all" / "summary.json"));
  const std::string csv = read(root / "all" / "runs.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 10);  // header + 9 runs
  // Merging a shard twice is an error, not a silently doubled campaign.
  EXPECT_EQ(run("merge " + (root / "s1").string() + " " + (root / "s1").string() + " --out " + (root / "bad").string()).code, 2);
  EXPECT_EQ(run("sweep " + kScenarios + "paper_helix.yaml --out " + (root / "none").string()).code, 2);  // no uncertainty
  EXPECT_EQ(run(base + " --shard 3/2 --out " + (root / "x").string()).code, 2);
  fs::remove_all(root);
  // The worst run is flown again for the figures: never a sample that was not flown. With Izz raised
  // alone, vertex 0 (everything else at 0.6) is no rigid body's and comes first.
  const fs::path w = root / "worst";
  const Result ws = run("sweep " + kScenarios + "circle_uncertainty.yaml --set duration_s=2 --set 'uncertainty.parameters.Izz=[1.4,1.6]' "
                        "--sampling vertices --out " + w.string());
  ASSERT_EQ(ws.code, 0) << ws.output;
  const std::string runs = read(w / "runs.csv");
  ASSERT_NE(runs.find("\n0,0.59999999999999998,0.59999999999999998,0.59999999999999998,1.3999999999999999,invalid_config"),
            std::string::npos) << runs;
  // Its metrics are those of the ok row with the largest position ISE (the same run: bit for bit).
  std::vector<std::string> names;
  const std::vector<quadtrack::SweepRow> rows = quadtrack::parse_runs_csv(runs, names, "runs.csv");
  const quadtrack::SweepRow* want = nullptr;
  for (const quadtrack::SweepRow& r : rows)
    if (r.status == quadtrack::ExitCode::ok && (!want || r.ise[0] + r.ise[1] + r.ise[2] > want->ise[0] + want->ise[1] + want->ise[2]))
      want = &r;
  ASSERT_NE(want, nullptr);
  const nlohmann::json wm = nlohmann::json::parse(read(w / "worst_run" / "metrics.json"));
  EXPECT_EQ(wm["ise"]["x"].get<double>(), want->ise[0]) << "worst run is not sample " << want->index;
  fs::remove_all(root);
}

TEST(Cli, TuneBaselineJsonIsDeterministicAndNamesTheChosenWeight) {
  const std::string args = "tune-baseline " + kScenarios + "paper_circle.yaml " + kScenarios +
                           "paper_circle_baseline.yaml --json --set duration_s=10 --r-min 0.01 --r-max 1";
  const Result a = run(args + " --threads 1"), b = run(args + " --threads 2");
  ASSERT_EQ(a.code, 0) << a.output;
  EXPECT_EQ(a.output, b.output);
  const nlohmann::json j = nlohmann::json::parse(a.output);
  EXPECT_GE(j["chosen_R_z"].get<double>(), 0.01);
  EXPECT_LE(j["chosen_R_z"].get<double>(), 1.0);
  EXPECT_EQ(j["evaluated"].size() >= 9, true);
  // The wrong controller order is invalid input.
  EXPECT_EQ(run("tune-baseline " + kScenarios + "paper_circle_baseline.yaml " + kScenarios + "paper_circle.yaml").code, 2);
}

}  // namespace

TEST(Cli, ControllersListsTheRegistryAndTheReadmeTablesAreItsOutput) {
  const Result list = run("controllers");
  ASSERT_EQ(list.code, 0) << list.output;
  for (const char* name : {"underactuated_hinf", "fully_actuated_hinf_mpcxyz", "cascade_pid", "geometric_se3"})
    EXPECT_NE(list.output.find(name), std::string::npos) << name;
  const Result json = run("controllers --json");
  ASSERT_EQ(json.code, 0);
  const nlohmann::json j = nlohmann::json::parse(json.output);
  ASSERT_EQ(j.size(), 5u);
  EXPECT_EQ(j[3]["tuned_by_compare"], "controller.cascade_pid.bandwidth_radps");
  EXPECT_EQ(j[1]["implements"], "underactuated_hinf");  // the float32 core: the paper's law in other arithmetic
  for (const auto& c : j)
    for (const auto& p : c["parameters"])
      for (const char* k : {"key", "unit", "default", "range", "description"}) EXPECT_TRUE(p.contains(k)) << c["name"];
  // docs/scenario.md's controller tables are exactly the registry's --markdown output (regenerate with it).
  const Result md = run("controllers --markdown");
  ASSERT_EQ(md.code, 0);
  const std::string page = read(QUADTRACK_SOURCE_DIR "/docs/scenario.md");
  EXPECT_NE(page.find("<!-- controllers: generated by `quadtrack controllers --markdown` -->\n" + md.output +
                        "<!-- /controllers -->"),
            std::string::npos)
      << "docs/scenario.md's controller tables differ from `quadtrack controllers --markdown` (run tools/doc_tables.py)";
}

// The scenario schema's table in docs/scenario.md is `quadtrack schema --markdown`, and the rows of the schema's and
// the controllers' tables are exactly the declared keys (`quadtrack schema --json`): no more, no fewer.
TEST(Cli, TheScenarioPagesKeyTablesListExactlyTheDeclaredKeys) {
  const Result md = run("schema --markdown");
  ASSERT_EQ(md.code, 0) << md.output;
  const std::string page = read(QUADTRACK_SOURCE_DIR "/docs/scenario.md");
  ASSERT_NE(page.find("<!-- schema: generated by `quadtrack schema --markdown` -->\n" + md.output + "<!-- /schema -->"),
            std::string::npos)
      << "docs/scenario.md's schema table differs from `quadtrack schema --markdown` (run tools/doc_tables.py)";
  const Result json = run("schema --json");
  ASSERT_EQ(json.code, 0);
  std::set<std::string> declared_keys, rows;
  const nlohmann::json schema = nlohmann::json::parse(json.output);
  for (const auto& f : schema["fields"]) declared_keys.insert(f["key"].get<std::string>());
  const std::size_t from = page.find("<!-- schema:"), to = page.find("<!-- /controllers -->");
  ASSERT_LT(from, to);
  const std::string tables = page.substr(from, to - from);
  for (std::size_t p = 0; (p = tables.find("\n| `", p)) != std::string::npos; ++p) {
    const std::size_t end = tables.find('`', p + 4);
    rows.insert(tables.substr(p + 4, end - p - 4));
  }
  for (const std::string& k : declared_keys) EXPECT_TRUE(rows.count(k)) << "docs/scenario.md lists no row for " << k;
  for (const std::string& k : rows) EXPECT_TRUE(declared_keys.count(k)) << "docs/scenario.md lists " << k << ", which is not declared";
  EXPECT_GE(declared_keys.size(), 140u);  // 147 when this was written: fewer means declarations were lost
}

namespace {

struct ArgvResult {
  int code;
  std::string output;
};
ArgvResult run_argv(std::vector<std::string> argv) {
  ArgvResult r;
  argv.insert(argv.begin(), QUADTRACK_BIN);
  r.code = quadtrack::run_process(argv, {.output = &r.output});
  return r;
}

}  // namespace

// The campaign's scripts without a cluster: bash runs them as Slurm would (SLURM_ARRAY_TASK_ID set per
// task), from a directory whose name the shell must not parse; the merged result is the unsharded sweep's,
// byte for byte. (tests/slurm/test_slurm_campaign.py does the same through a real slurmctld.)
TEST(Cli, CampaignScriptsQuoteEveryPathAndReproduceTheUnshardedSweep) {
  const fs::path root = scratch("campaign");
  const fs::path dir = root / "a b" / "it's $(touch pwned)";
  fs::create_directories(dir.parent_path());
  const std::vector<std::string> sweep_args{kScenarios + "circle_uncertainty.yaml", "--samples", "6", "--set", "duration_s=3"};
  std::vector<std::string> argv{"campaign", "slurm"};
  argv.insert(argv.end(), sweep_args.begin(), sweep_args.end());
  for (const char* a : {"--shards", "3", "--partition", "debug", "--time", "0:10:00", "--out"}) argv.push_back(a);
  argv.push_back(dir.string());
  const ArgvResult made = run_argv(argv);
  ASSERT_EQ(made.code, 0) << made.output;
  EXPECT_NE(made.output.find("shards to run: 1-3"), std::string::npos) << made.output;
  const std::string script = read(dir / "campaign.sbatch");
  EXPECT_NE(script.find("#SBATCH --array=1-3\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --partition=debug\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --time=0:10:00\n"), std::string::npos);
  EXPECT_NE(script.find("campaign='" + (root / "a b").string() + "/it'\\''s $(touch pwned)'\n"), std::string::npos) << script;
  for (const char* f : {"campaign.sbatch", "merge.sbatch"})
    EXPECT_EQ(quadtrack::run_process({"bash", "-n", (dir / f).string()}), 0) << f;
  for (int k = 1; k <= 3; ++k)
    ASSERT_EQ(quadtrack::run_process({"env", "SLURM_ARRAY_TASK_ID=" + std::to_string(k), "SLURM_CPUS_PER_TASK=1", "bash",
                                      (dir / "campaign.sbatch").string()}),
              0)
        << read(dir / "logs" / ("shard_" + std::to_string(k) + ".log"));
  ASSERT_EQ(quadtrack::run_process({"bash", (dir / "merge.sbatch").string()}), 0) << read(dir / "logs" / "merge.log");
  EXPECT_FALSE(fs::exists(fs::current_path() / "pwned"));
  EXPECT_FALSE(fs::exists(dir.parent_path() / "pwned"));
  std::vector<std::string> plain{"sweep"};
  plain.insert(plain.end(), sweep_args.begin(), sweep_args.end());
  for (const char* a : {"--threads", "1", "--no-figures", "--out"}) plain.push_back(a);
  plain.push_back((root / "unsharded").string());
  ASSERT_EQ(run_argv(plain).code, 0);
  for (const char* f : {"runs.csv", "summary.json"}) EXPECT_EQ(read(dir / "merged" / f), read(root / "unsharded" / f)) << f;
  // Everything is there now: a re-run has no shard to submit.
  const ArgvResult again = run_argv(argv);
  ASSERT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("shards to run: none"), std::string::npos) << again.output;
  fs::remove_all(root);
}

TEST(Cli, CampaignRefusesBadSchedulerOptionsAndDirectoriesNotItsOwn) {
  const fs::path root = scratch("campaign_bad");
  fs::create_directories(root / "mine");
  std::ofstream(root / "mine" / "notes.txt") << "a user's file\n";
  const std::string sc = kScenarios + "circle_uncertainty.yaml";
  const ArgvResult user = run_argv({"campaign", "slurm", sc, "--shards", "2", "--out", (root / "mine").string()});
  EXPECT_EQ(user.code, 2) << user.output;
  EXPECT_TRUE(fs::exists(root / "mine" / "notes.txt"));
  const ArgvResult time = run_argv({"campaign", "slurm", sc, "--shards", "2", "--time", "1\n#SBATCH --x", "--out", (root / "t").string()});
  EXPECT_EQ(time.code, 2) << time.output;
  EXPECT_NE(time.output.find("--time"), std::string::npos) << time.output;
  const ArgvResult part = run_argv({"campaign", "slurm", sc, "--shards", "2", "--partition", "a b", "--out", (root / "p").string()});
  EXPECT_EQ(part.code, 2) << part.output;
  EXPECT_NE(part.output.find("--partition"), std::string::npos) << part.output;
  const ArgvResult none = run_argv({"campaign", "slurm", kScenarios + "paper_circle.yaml", "--shards", "2", "--out", (root / "n").string()});
  EXPECT_EQ(none.code, 2) << none.output;
  EXPECT_NE(none.output.find("uncertainty"), std::string::npos) << none.output;
  EXPECT_FALSE(fs::exists(root / "t") || fs::exists(root / "p") || fs::exists(root / "n"));
  fs::remove_all(root);
}
