// The baseline "MPCxyz + NL H∞" (IMPLEMENTATION_NOTES §6) and its tuning protocol.
#include <gtest/gtest.h>

#include "sim/sampler.hpp"

#include <cmath>

#include "control/baseline.hpp"
#include "control/underactuated_hinf.hpp"
#include "experiments/runner.hpp"
#include "experiments/report_data.hpp"
#include "io/scenario_loader.hpp"
#include "experiments/tuning.hpp"
#include "model/lagrangian.hpp"
#include "test_support.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

TEST(Baseline, AttitudeLawIsTheFullyActuatedFormula) {
  const VehicleParams p;
  const HinfWeights w;
  for (int i = 0; i < 200; ++i) {
    FullyActuatedHinf law(p, InnerParams{});
    const VehicleState s = test::random_state();
    const Vector3d ed = test::random_euler() * 0.5, edd = test::random_vector(-1, 1), eddd = test::random_vector(-5, 5);
    const Vector3d tau = law.update(s, ed, edd, eddd, 1e-3);
    // τ = M η̈_c + C η̇ with the eq. 28 closed-form gains, I_aa → M, C_aa → C (3×3).
    const Matrix3d M = inertia_matrix(s.euler_rad, p.inertia_kgm2);
    const Matrix3d C = coriolis_matrix(s.euler_rad, s.euler_rate_radps, p.inertia_kgm2);
    const double sq = std::sqrt(w.omega2 * w.omega2 + 2 * w.omega1 * w.omega3);
    const Matrix3d A = M.inverse() * (C + Matrix3d::Identity() / (w.omega_u * w.omega_u));
    const Matrix3d KD = sq / w.omega1 * Matrix3d::Identity() + A;
    const Matrix3d KP = w.omega3 / w.omega1 * Matrix3d::Identity() + sq / w.omega1 * A;
    Vector3d e = s.euler_rad - ed;
    e.z() = std::remainder(e.z(), 2 * 3.141592653589793);
    const Vector3d eta_c = eddd - KD * (s.euler_rate_radps - edd) - KP * e;  // ∫e = 0 on the first step
    const Vector3d expected = M * eta_c + C * s.euler_rate_radps;
    // Gains up to ~1e5 s⁻² on errors of O(1): compare relative to the torque's size.
    EXPECT_LT((tau - expected).norm(), 1e-10 * (1 + expected.norm()));
  }
}

TEST(Baseline, AttitudeLawEqualsTheUnderactuatedTorqueRows) {
  // IMPLEMENTATION_NOTES §6: the torque rows of eq. 29 are the fully actuated law with the same gains,
  // step after step (integrals included). This is why the φ, θ, ψ ISE ratios of Table 2 stay near 1.
  const VehicleParams p;
  FullyActuatedHinf fa(p, InnerParams{});
  UnderactuatedHinf ua(p, InnerParams{});
  for (int i = 0; i < 200; ++i) {
    const VehicleState s = test::random_state();
    ActiveReference r;
    r.q << s.position_m.z() + test::uniform(-0.2, 0.2), test::random_euler() * 0.5;
    r.q_dot << 0, test::random_vector(-1, 1);
    r.q_ddot << 0, test::random_vector(-5, 5);
    const Vector3d tau = fa.update(s, r.q.tail<3>(), r.q_dot.tail<3>(), r.q_ddot.tail<3>(), 1e-3);
    const InnerOutput u = ua.update(s, r, 1e-3);
    EXPECT_LT((tau - u.gamma_a.tail<3>()).norm(), 1e-9 * (1 + tau.norm())) << "step " << i;
  }
}

TEST(Baseline, NineStateMpcReducesToTheSixStateOneWithoutTheZBlock) {
  // The error model is block-diagonal in x, y, z (and so are Q, R and the DARE terminal weight), so the
  // xy moves of the 9-state MPC equal those of the 6-state MPC for any z error.
  const VehicleParams p;
  const OuterParams o;
  ReferenceParams rp;
  rp.type = ReferenceType::circle3d;
  rp.radius_m = 0.5;
  rp.angular_rate_radps = 0.157;
  rp.z0_m = 3;
  rp.z_amplitude_m = 2;
  const auto ref = make_reference(rp);
  XyMpc six(p, o);
  XyzMpc nine(p, o, ZWeights{});
  for (int k = 0; k < 20; ++k) {
    VehicleState s = test::random_state();
    s.euler_rad.head<2>() *= 0.2;
    const double t = 0.1 * k;
    SetpointPreview preview;
    fill_preview(*ref, t, six.preview_request(), preview);
    const OuterOutput a = six.update(s, preview.at[0], &preview);
    const XyzMpc::Output b = nine.update(s, preview.at[0], &preview);
    EXPECT_LT((a.u_tilde - b.xy.u_tilde).norm(), 1e-12);
    EXPECT_NEAR(a.attitude.roll_rad, b.xy.attitude.roll_rad, 1e-12);
  }
}

TEST(Baseline, BothStructuresTrackTheCircleWithExactModelMatching) {
  std::vector<Scenario> s;
  for (const char* f : {"paper_circle.yaml", "paper_circle_baseline.yaml"}) {
    Scenario v = nominal_plant(load_scenario(kScenarios + f));
    v.disturbances.clear();
    s.push_back(v);
  }
  for (const RunOutput& r : run_scenarios(s, 2, Record::full_rate)) {
    ASSERT_EQ(r.sim.status.code, ExitCode::ok);
    const TrackingMetrics m = compute_metrics(r.sim.record, 10.0, 40.0);
    // After the 0.5 m initial offset has gone, the circle (0.08 m/s horizontally) is tracked to a few
    // millimetres RMS in position and a few milliradians in attitude by both.
    for (int i = 0; i < 3; ++i) EXPECT_LT(m.rmse[i], 1e-2) << r.scenario.controller << " " << kStateNames[i];
    for (int i = 3; i < 6; ++i) EXPECT_LT(m.rmse[i], 1e-3) << r.scenario.controller << " " << kStateNames[i];
  }
}

TEST(Baseline, TuningIsDeterministicAndTheShippedWeightIsItsResult) {
  const Scenario p = load_scenario(kScenarios + "paper_circle.yaml");
  const Scenario b = load_scenario(kScenarios + "paper_circle_baseline.yaml");
  const BaselineTuning one = tune_baseline_z(p, b, 0.02, 1e-4, 1e3, 1);
  const BaselineTuning two = tune_baseline_z(p, b, 0.02, 1e-4, 1e3, 2);
  ASSERT_EQ(one.evaluated.size(), two.evaluated.size());
  for (std::size_t i = 0; i < one.evaluated.size(); ++i) {
    EXPECT_EQ(one.evaluated[i].R_z, two.evaluated[i].R_z);
    EXPECT_EQ(one.evaluated[i].ise_z, two.evaluated[i].ise_z);  // bit-identical whatever the thread count
  }
  EXPECT_EQ(one.chosen_R_z, two.chosen_R_z);
  EXPECT_DOUBLE_EQ(b.outer_z.R, one.chosen_R_z) << "re-freeze controller.outer.R_z in paper_circle_baseline.yaml";
  EXPECT_DOUBLE_EQ(ZWeights{}.R, one.chosen_R_z) << "re-freeze ZWeights::R (the default compare and sweep use)";
  // The z ISE grows with R_z over the searched range (a less aggressive altitude MPC).
  for (std::size_t i = 1; i < 29; ++i) EXPECT_GE(one.evaluated[i].ise_z, one.evaluated[i - 1].ise_z * 0.999);
}

TEST(Baseline, TuningBisectsToTheToleranceWhenTheTargetIsInRange) {
  // Make the target reachable: without integral action the proposed controller keeps a z offset after
  // the A_z step at 10 s, which lifts its z ISE above the baseline's floor.
  Scenario p = load_scenario(kScenarios + "paper_circle.yaml", {"duration_s=20"});
  const Scenario b = load_scenario(kScenarios + "paper_circle_baseline.yaml", {"duration_s=20"});
  p.inner.weights.omega3 = 0.0;
  const BaselineTuning t = tune_baseline_z(p, b, 0.01, 1e-4, 1e3, 2);
  ASSERT_TRUE(t.matched) << "target " << t.target_ise_z << " floor " << t.floor_ise_z;
  EXPECT_LE(std::abs(t.relative_gap()), 0.01);
}

}  // namespace
}  // namespace quadtrack
