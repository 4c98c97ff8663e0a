// The dense QP solver (math/dense_qp.hpp): KKT conditions, the unconstrained case, infeasibility, and
// agreement with an independent solver (CVXOPT's interior-point qp, tools/qp_oracle.py) on 10,000
// random problems of the constrained MPC's size, degenerate and infeasible ones among them.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include <nlohmann/json.hpp>

#include "scratch.hpp"
#include "experiments/runner.hpp"
#include "io/process.hpp"
#include "io/scenario_loader.hpp"
#include "control/baseline.hpp"
#include "control/xy_mpc.hpp"
#include "math/dense_qp.hpp"

namespace quadtrack {
namespace {

struct Qp {
  Eigen::MatrixXd H, A;
  Eigen::VectorXd g, b;
  bool infeasible_by_construction = false;
};

/// A random strictly convex QP with n variables and m constraints. Kinds: 0 generic (feasible at a
/// random point, some constraints tight there: degenerate vertices), 1 with duplicated and parallel
/// constraints (redundant normals), 2 with a contradictory pair (infeasible), 3 with a box, as the MPC's
/// rate limits.
Qp random_qp(std::mt19937_64& gen, int n, int m, int kind) {
  std::normal_distribution<double> N(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Qp q;
  Eigen::MatrixXd L(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) L(i, j) = N(gen);
  q.H = L * L.transpose() + (0.1 + U(gen)) * Eigen::MatrixXd::Identity(n, n);
  q.g.resize(n);
  for (int i = 0; i < n; ++i) q.g[i] = 3.0 * N(gen);
  Eigen::VectorXd z0(n);
  for (int i = 0; i < n; ++i) z0[i] = N(gen);
  q.A.resize(m, n);
  q.b.resize(m);
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < n; ++c) q.A(r, c) = N(gen);
    const double slack = U(gen) < 0.3 ? 0.0 : U(gen);  // tight at z0 for about 30 %: degenerate
    q.b[r] = q.A.row(r).dot(z0) + slack;
  }
  if (kind == 1 && m >= 3) {
    q.A.row(1) = q.A.row(0);
    q.b[1] = q.b[0];  // an exact duplicate
    q.A.row(2) = 2.5 * q.A.row(0);
    q.b[2] = 2.5 * q.b[0] + 0.1;  // parallel, redundant
  }
  if (kind == 2 && m >= 2) {
    q.A.row(1) = -q.A.row(0);
    q.b[1] = -q.b[0] - 0.5;  // a z ≤ b and a z ≥ b + 0.5
    q.infeasible_by_construction = true;
  }
  if (kind == 3 && m >= 2 * n) {  // a box around z0 (so still feasible), tight on some sides
    for (int i = 0; i < n; ++i) {
      q.A.row(2 * i).setZero();
      q.A(2 * i, i) = 1.0;
      q.b[2 * i] = z0[i] + (U(gen) < 0.3 ? 0.0 : U(gen));
      q.A.row(2 * i + 1).setZero();
      q.A(2 * i + 1, i) = -1.0;
      q.b[2 * i + 1] = -z0[i] + (U(gen) < 0.3 ? 0.0 : U(gen));
    }
  }
  return q;
}

/// The KKT residuals of (z, λ): stationarity ‖Hz + g + Aᵀλ‖∞, primal max(Az − b)⁺, dual max(−λ)⁺,
/// complementarity max |λ_i (a_iᵀz − b_i)|.
struct Kkt {
  double stationarity = 0, primal = 0, dual = 0, complementarity = 0;
};
Kkt kkt(const Qp& q, const Eigen::VectorXd& z, const Eigen::VectorXd& lambda) {
  Kkt k;
  k.stationarity = (q.H * z + q.g + q.A.transpose() * lambda).lpNorm<Eigen::Infinity>();
  for (int i = 0; i < q.A.rows(); ++i) {
    const double s = q.A.row(i).dot(z) - q.b[i];
    k.primal = std::max(k.primal, s);
    k.dual = std::max(k.dual, -lambda[i]);
    k.complementarity = std::max(k.complementarity, std::abs(lambda[i] * s));
  }
  return k;
}

TEST(DenseQp, ReturnsTheUnconstrainedOptimumWhenNoConstraintIsActive) {
  std::mt19937_64 gen(11);
  for (int trial = 0; trial < 200; ++trial) {
    Qp q = random_qp(gen, 6, 24, 0);
    const Eigen::VectorXd free = -q.H.llt().solve(q.g);
    q.b = q.A * free + Eigen::VectorXd::Constant(24, 0.5);  // every constraint slack at the free optimum
    DenseQp qp(6, 24);
    const QpResult r = qp.solve(q.H, q.g, q.A, q.b);
    ASSERT_EQ(r.status, QpStatus::optimal);
    EXPECT_EQ(r.iterations, 0);
    EXPECT_TRUE(qp.active().empty());
    // The same arithmetic as −H⁻¹g up to how H⁻¹ is applied (explicit inverse vs LLT solve): 1e-12.
    EXPECT_LT((qp.z() - free).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + free.lpNorm<Eigen::Infinity>()));
  }
}

TEST(DenseQp, SolutionsSatisfyTheKktConditions) {
  std::mt19937_64 gen(12);
  int active_total = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const int kind = trial % 4 == 2 ? 0 : trial % 4;  // feasible kinds only
    const Qp q = random_qp(gen, 6, 4 + trial % 33, kind);
    DenseQp qp(6, static_cast<int>(q.A.rows()));
    const QpResult r = qp.solve(q.H, q.g, q.A, q.b);
    ASSERT_EQ(r.status, QpStatus::optimal) << "trial " << trial;
    const Kkt k = kkt(q, qp.z(), qp.all_multipliers());
    // Residuals of a direct method on well-scaled data (|H|, |A|, |b| of order 1–10): rounding, < 1e-9.
    EXPECT_LT(k.stationarity, 1e-9) << trial;
    EXPECT_LT(k.primal, 1e-9) << trial;
    EXPECT_LT(k.dual, 1e-12) << trial;
    EXPECT_LT(k.complementarity, 1e-9) << trial;
    active_total += static_cast<int>(qp.active().size());
  }
  EXPECT_GT(active_total, 2000);  // the problems do exercise the active set
}

TEST(DenseQp, ReportsAnInfeasibleProblem) {
  std::mt19937_64 gen(13);
  for (int trial = 0; trial < 500; ++trial) {
    const Qp q = random_qp(gen, 6, 2 + trial % 20, 2);
    DenseQp qp(6, static_cast<int>(q.A.rows()));
    EXPECT_EQ(qp.solve(q.H, q.g, q.A, q.b).status, QpStatus::infeasible) << trial;
  }
  // The smallest: z ≤ 0 and z ≥ 1.
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(1, 1), A(2, 1);
  A << 1, -1;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(1), b(2);
  b << 0, -1;
  DenseQp qp(1, 2);
  EXPECT_EQ(qp.solve(H, g, A, b).status, QpStatus::infeasible);
}

TEST(DenseQp, AWarmStartGivesTheSameSolutionInFewerIterations) {
  std::mt19937_64 gen(14);
  int cold = 0, warm = 0;
  for (int trial = 0; trial < 500; ++trial) {
    Qp q = random_qp(gen, 6, 24, 0);
    DenseQp a(6, 24), b(6, 24);
    ASSERT_EQ(a.solve(q.H, q.g, q.A, q.b).status, QpStatus::optimal);
    const std::vector<int> previous = a.active();
    q.g += 1e-3 * Eigen::VectorXd::Ones(6);  // the next MPC step: a slightly different problem
    const QpResult rc = a.solve(q.H, q.g, q.A, q.b);
    const QpResult rw = b.solve(q.H, q.g, q.A, q.b, &previous);
    ASSERT_EQ(rw.status, QpStatus::optimal);
    // The solution is unique (H > 0), whichever order the constraints are added in: rounding only.
    EXPECT_LT((a.z() - b.z()).lpNorm<Eigen::Infinity>(), 1e-9);
    cold += rc.iterations;
    warm += rw.iterations;
  }
  EXPECT_LE(warm, cold);
}

TEST(DenseQp, TheIterationCapFallsBackToTheUnconstrainedMinimiser) {
  // min ½|z|² − 10·1ᵀz subject to z_i ≤ 1: all six bounds become active, one per iteration.
  const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(6, 6), A = Eigen::MatrixXd::Identity(6, 6);
  const Eigen::VectorXd g = Eigen::VectorXd::Constant(6, -10.0), b = Eigen::VectorXd::Ones(6);
  DenseQp qp(6, 6);
  ASSERT_EQ(qp.solve(H, g, A, b).status, QpStatus::optimal);
  EXPECT_EQ(qp.active().size(), 6u);
  EXPECT_LT((qp.z() - b).norm(), 1e-12);
  qp.max_iterations = 3;
  EXPECT_EQ(qp.solve(H, g, A, b).status, QpStatus::iteration_limit);
  EXPECT_LT((qp.z() + g).norm(), 1e-12);  // the documented fallback: −H⁻¹g, not a half-built iterate
  EXPECT_TRUE(qp.active().empty());
}

std::string python_with(const char* module) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("QUADTRACK_PYTHON"); env && *env) candidates.emplace_back(env);
  candidates.emplace_back("/usr/bin/python3");
  for (const std::string& py : candidates)
    if (run_process({py, "-c", std::string("import ") + module}, {.quiet = true}) == 0) return py;
  return "";
}

TEST(DenseQp, AgreesWithCvxoptOnTenThousandRandomProblems) {
  const std::string py = python_with("cvxopt");
  if (py.empty()) GTEST_SKIP() << "python3-cvxopt is not installed (scripts/setup.sh installs it)";
  std::mt19937_64 gen(2026);
  std::vector<Qp> cases;
  nlohmann::json j;
  j["cases"] = nlohmann::json::array();
  for (int i = 0; i < 10000; ++i) {
    // The MPC's size: 2·Nu = 6 moves; 8 tilt faces per move and the rate limits give up to 36 rows.
    cases.push_back(random_qp(gen, 6, i % 37, i % 4));
    const Qp& q = cases.back();
    nlohmann::json c;
    auto rows = [](const Eigen::MatrixXd& m) {
      nlohmann::json r = nlohmann::json::array();
      for (int a = 0; a < m.rows(); ++a) {
        nlohmann::json row = nlohmann::json::array();
        for (int b = 0; b < m.cols(); ++b) row.push_back(m(a, b));
        r.push_back(row);
      }
      return r;
    };
    c["H"] = rows(q.H);
    c["A"] = rows(q.A);
    c["g"] = std::vector<double>(q.g.data(), q.g.data() + q.g.size());
    c["b"] = std::vector<double>(q.b.data(), q.b.data() + q.b.size());
    j["cases"].push_back(c);
  }
  const auto dir = quadtrack::test_tmp() / ("quadtrack_qp_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cases.json") << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::strict);
  ASSERT_EQ(run_process({py, QUADTRACK_SOURCE_DIR "/tools/qp_oracle.py", (dir / "cases.json").string(),
                         (dir / "solutions.json").string()}),
            0);
  const nlohmann::json sol = nlohmann::json::parse(std::ifstream(dir / "solutions.json"));
  std::filesystem::remove_all(dir);
  int compared = 0, infeasible = 0, active = 0, unknown = 0;
  double worst = 0.0;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Qp& q = cases[i];
    DenseQp qp(6, static_cast<int>(q.A.rows()));
    const QpResult r = qp.solve(q.H, q.g, q.A, q.b);
    const std::string theirs = sol["solutions"][i]["status"];
    if (q.infeasible_by_construction) {
      EXPECT_EQ(r.status, QpStatus::infeasible) << i;
      EXPECT_NE(theirs, "optimal") << i;  // the oracle finds no solution either
      ++infeasible;
      continue;
    }
    ASSERT_EQ(r.status, QpStatus::optimal) << i;
    // CVXOPT says "unknown" when it stops short of its (here extreme) tolerances; its iterate is then
    // still compared, and must agree as closely.
    ASSERT_TRUE(theirs == "optimal" || theirs == "unknown") << i << ": " << theirs;
    unknown += theirs == "unknown";
    const std::vector<double> z = sol["solutions"][i]["z"];
    double diff = 0.0;
    for (int k = 0; k < 6; ++k) diff = std::max(diff, std::abs(z[static_cast<std::size_t>(k)] - qp.z()[k]));
    worst = std::max(worst, diff / (1.0 + qp.z().lpNorm<Eigen::Infinity>()));
    // Both solve the same strictly convex problem, whose minimiser is unique: agreement to 1e-8
    // (relative to the solution's size), the bar; the oracle is converged to ~1e-10.
    EXPECT_LT(diff, 1e-8 * (1.0 + qp.z().lpNorm<Eigen::Infinity>())) << "case " << i;
    ++compared;
    active += static_cast<int>(qp.active().size());
  }
  std::cout << "[qp] " << compared << " optimal problems agree with CVXOPT (worst relative difference " << worst
            << ", " << active << " active constraints in all; CVXOPT short of its tolerances on " << unknown << "); "
            << infeasible << " infeasible ones reported\n";
  EXPECT_GE(compared + infeasible, 10000);
  EXPECT_GT(infeasible, 1000);
}

// The constrained outer loop (controller.outer.tilt_handling: constrained) in closed loop.
Scenario aggressive_circle(const std::string& mode) {
  return load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/aggressive_circle.yaml", {"controller.outer.tilt_handling=" + mode});
}

double max_reference_tilt(const SimResult& sim) {
  double worst = 0.0;
  for (const Sample& s : sim.record) worst = std::max(worst, std::acos(std::cos(s.euler_ref.x()) * std::cos(s.euler_ref.y())));
  return worst;
}

TEST(ConstrainedMpc, KeepsTheTiltWithinTheLimitWithoutEverClamping) {
  const RunOutput clamp = run_scenario(aggressive_circle("clamp"), Record::full_rate);
  const RunOutput constrained = run_scenario(aggressive_circle("constrained"), Record::full_rate);
  ASSERT_EQ(clamp.sim.status.code, ExitCode::ok);
  ASSERT_EQ(constrained.sim.status.code, ExitCode::ok);
  EXPECT_GT(clamp.sim.tilt_clamped_steps, 0);  // the scenario does make the limit bind
  EXPECT_EQ(constrained.sim.tilt_clamped_steps, 0);  // every QP solved, nothing clamped afterwards
  // The attitude reference (after the prefilter, whose outputs are convex combinations of its inputs, and
  // the tilt set {cφ cθ ≥ cos limit} is convex) stays within the limit: rounding only, 1e-9.
  EXPECT_LE(max_reference_tilt(constrained.sim), constrained.scenario.outer.max_tilt_rad + 1e-9);
}

/// Flown clamped and constrained, a scenario whose limits never bind gives the same ISE: the QP's answer
/// is then the unconstrained optimum, computed through H⁻¹ instead of an LDLT solve, so the runs agree to
/// rounding (1e-9 relative).
void expect_constrained_equals_clamped(const std::string& file) {
  const RunOutput a = run_scenario(load_scenario(file), Record::none);
  const RunOutput b = run_scenario(load_scenario(file, {"controller.outer.tilt_handling=constrained"}), Record::none);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(a.metrics.ise[static_cast<std::size_t>(i)], b.metrics.ise[static_cast<std::size_t>(i)],
                                          1e-9 * a.metrics.ise[static_cast<std::size_t>(i)]) << file << " " << i;
}

TEST(ConstrainedMpc, IsTheUnconstrainedMpcWhereNoLimitBinds) {
  // The paper's circle never reaches its 0.6 rad limit.
  expect_constrained_equals_clamped(QUADTRACK_SOURCE_DIR "/scenarios/paper_circle.yaml");
}

// The baseline's 9-state MPC, constrained: the same tilt polygon on [ũx ũy] and the thrust bounds on Ũ1.
// The scenario's wrench actuator is capped at 11.6 N (hover on the +40 % plant takes 10.2 N, the
// transient and the −1 N z disturbance more), which the constrained MPC takes as its bounds.
Scenario aggressive_baseline(const std::string& mode) {
  return load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/aggressive_circle.yaml",
                       {"controller.type=fully_actuated_hinf_mpcxyz", "controller.outer.tilt_handling=" + mode,
                        "plant.actuator.thrust_max_n=11.6"});
}

TEST(ConstrainedMpc, TheBaselineKeepsItsTiltAndThrustWithinTheirBounds) {
  const RunOutput clamp = run_scenario(aggressive_baseline("clamp"), Record::full_rate);
  const RunOutput constrained = run_scenario(aggressive_baseline("constrained"), Record::full_rate);
  ASSERT_EQ(clamp.sim.status.code, ExitCode::ok);
  ASSERT_EQ(constrained.sim.status.code, ExitCode::ok);
  auto max_thrust_cmd = [](const SimResult& sim) {
    double m = -1e300;
    for (const Sample& s : sim.record) m = std::max(m, s.command[0]);  // U1
    return m;
  };
  const double cap = 11.6;
  EXPECT_GT(clamp.sim.tilt_clamped_steps, 0);    // the tilt limit binds
  EXPECT_GT(max_thrust_cmd(clamp.sim), cap + 0.1);  // and the clamped MPC asks for more than the cap
  EXPECT_EQ(constrained.sim.tilt_clamped_steps, 0);
  // The QP's bounds hold to its feasibility tolerance (1e-10 relative): 1e-9 N, and 1e-9 rad of tilt.
  EXPECT_LE(max_thrust_cmd(constrained.sim), cap + 1e-9);
  EXPECT_LE(max_reference_tilt(constrained.sim), constrained.scenario.outer.max_tilt_rad + 1e-9);
}

// The rate limit |Δu^c| ≤ max_accel_rate·Δt/g per axis holds from the first move after a reset (the
// vehicle's present thrust direction stands for the last command), and while a rate row holds the first
// move back, the integrals integrate conditionally, as on the tilt polygon: a 2 m error held for 20 steps
// never grows |∫x̃|. Before, the first move was free of the rate rows and ∫x̃ grew by 2 m·0.1 s a step.
TEST(ConstrainedMpc, TheRateLimitHoldsFromTheFirstMoveAndStopsTheIntegrals) {
  Scenario sc = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml",
                              {"controller.outer.tilt_handling=constrained", "controller.outer.max_accel_rate_mps3=2"});
  XyMpc mpc(sc.vehicle, sc.outer);
  const double step = 2.0 * sc.outer.dt_s / sc.vehicle.gravity_mps2;  // 0.0204 per axis and MPC step
  VehicleState s;
  s.position_m = Vector3d(-2.0, 0.0, 1.0);  // 2 m behind a hover setpoint: the MPC wants a large tilt
  s.euler_rad = Vector3d(0.0, 0.05, 0.0);   // already pitched: u_x = sin 0.05 to start from
  Setpoint r;
  r.position_m = Vector3d(0.0, 0.0, 1.0);
  Eigen::Vector2d last = thrust_direction_xy(s.euler_rad);
  for (int k = 0; k < 20; ++k) {
    const OuterOutput o = mpc.update(s, r, nullptr, false);
    ASSERT_TRUE(o.valid);
    ASSERT_EQ(o.qp_status, QpStatus::optimal) << k;
    // The QP's feasibility tolerance is 1e-10 relative: 1e-9 of a step.
    EXPECT_LE((o.u_c - last).lpNorm<Eigen::Infinity>(), step * (1 + 1e-9)) << "step " << k;
    last = o.u_c;
    EXPECT_EQ(mpc.state().integral.x(), 0.0) << "step " << k << ": ∫x̃ grew while the rate row held the move";
  }
  // The tilt still ramps at the rate allowed: 20 steps of 0.0204 from 0.05 reach the 0.45 rad it wants.
  EXPECT_GT(last.x(), 0.3);
}

// Recursive feasibility: the last command is kept inside the polygon (a fallback's clamp and the seed of
// a vehicle tilted past the limit are scaled onto it), so u^c_j = that command for every move meets every
// row and the QP is never infeasible, however tight the rate limit. Random runs just inside and outside the
// limits: vehicles tilted to twice the 0.3 rad limit, rate limits from 0.05 m/s³ (Δu = 5e-4 a step, far
// below the polygon's 1 − cos(π/faces) margin) to 50, 3 to 16 faces, errors to 3 m and references to
// 3 m/s² (which alone need up to 0.3 rad); the xy MPC and the baseline's xyz MPC (whose thrust rows
// bound Ũ1 alone, which is free per move). Before, a seed or a clamp on the disk could leave the polygon
// out of the rate box's reach, and the step fell back to the clamp. In double; the float32 core's QP
// resolves rate steps down to its tolerance only, and refuses rate limits below 0.01 m/s³ (CoreExport).
TEST(ConstrainedMpc, TheQpIsFeasibleAtEveryStepHoweverTightTheRateLimitInDouble) {
  std::mt19937_64 gen(3131);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int steps = 0;
  for (int faces : {3, 4, 8, 16})
    for (double rate : {0.05, 0.5, 50.0}) {
      Scenario sc = load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/paper_helix.yaml",
                                  {"controller.outer.tilt_handling=constrained", "controller.outer.max_tilt_rad=0.3"});
      sc.outer.tilt_faces = faces;
      sc.outer.max_accel_rate_mps3 = rate;
      for (int run = 0; run < 20; ++run) {
        XyMpc mpc(sc.vehicle, sc.outer);
        XyzMpc baseline(sc.vehicle, sc.outer, resolved_z_block(sc));
        VehicleState s;
        s.euler_rad = Vector3d(0.6 * u(gen), 0.6 * u(gen), 3.0 * u(gen));
        for (int k = 0; k < 25; ++k, ++steps) {
          s.position_m = Vector3d(3 * u(gen), 3 * u(gen), 1.0);
          s.velocity_mps = Vector3d(2 * u(gen), 2 * u(gen), 0.0);
          Setpoint r;
          r.position_m = Vector3d(0, 0, 1);
          r.acceleration_mps2 = Vector3d(2.1 * u(gen), 2.1 * u(gen), 0.0);
          const OuterOutput o = mpc.update(s, r, nullptr, false);
          ASSERT_TRUE(o.valid);
          ASSERT_EQ(o.qp_status, QpStatus::optimal) << faces << " faces, rate " << rate << ", run " << run << ", step " << k;
          const XyzMpc::Output b = baseline.update(s, r, nullptr);
          ASSERT_TRUE(b.xy.valid);
          ASSERT_EQ(b.xy.qp_status, QpStatus::optimal) << "baseline, " << faces << " faces, rate " << rate << ", step " << k;
          s.euler_rad.head<2>() = Eigen::Vector2d(o.attitude.roll_rad, o.attitude.pitch_rad);
        }
      }
    }
  EXPECT_EQ(steps, 4 * 3 * 20 * 25);
}

TEST(ConstrainedMpc, TheBaselineIsItsUnconstrainedMpcWhereNoLimitBinds) {
  // The paper's baseline circle reaches neither its tilt limit nor the 0..20 N thrust range.
  expect_constrained_equals_clamped(QUADTRACK_SOURCE_DIR "/scenarios/paper_circle_baseline.yaml");
}

TEST(ConstrainedMpc, ThrustBoundsOutOfOrderAreRefusedByName) {
  try {
    load_scenario(QUADTRACK_SOURCE_DIR "/scenarios/paper_circle_baseline.yaml",
                  {"controller.outer.thrust_min_n=12", "controller.outer.thrust_max_n=11"});
    FAIL() << "accepted thrust_max_n < thrust_min_n";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("controller.outer.thrust_max_n"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("11"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadtrack
