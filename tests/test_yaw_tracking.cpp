// Fast yaw (controller.outer.attitude_update: inner; control/yaw_tracking.hpp): eq. 34 inverted along a
// trajectory, against the per-instant inversion and its finite differences; and the closed loop.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "control/core_params.hpp"
#include "control/virtual_vehicle.hpp"
#include "control/xy_mpc.hpp"
#include "control/yaw_tracking.hpp"
#include "experiments/design.hpp"
#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"

namespace quadtrack {
namespace {

// A smooth thrust-direction path inside the tilt disk and a swinging yaw, with analytic derivatives.
struct Path {
  static Eigen::Vector2d u(double t) { return {0.3 * std::cos(1.3 * t) + 0.05, 0.25 * std::sin(0.9 * t)}; }
  static Eigen::Vector2d u_dot(double t) { return {-0.39 * std::sin(1.3 * t), 0.225 * std::cos(0.9 * t)}; }
  static Eigen::Vector2d u_ddot(double t) { return {-0.507 * std::cos(1.3 * t), -0.2025 * std::sin(0.9 * t)}; }
  static double psi(double t) { return 1.2566 * std::sin(2.5 * t) + 0.4; }
  static double psi_dot(double t) { return 1.2566 * 2.5 * std::cos(2.5 * t); }
  static double psi_ddot(double t) { return -1.2566 * 6.25 * std::sin(2.5 * t); }
  static AttitudeTrajectory at(double t) {
    return attitude_trajectory_from_directions(u(t), u_dot(t), u_ddot(t), psi(t), psi_dot(t), psi_ddot(t), 0.6);
  }
};

TEST(YawTracking, AnglesAreEq34AndRatesAndAccelerationsItsTimeDerivatives) {
  for (double t : {0.1, 0.8, 1.7, 2.9, 4.4}) {
    const AttitudeTrajectory a = Path::at(t);
    // GIVEN a path inside the disk (‖u‖ ≤ 0.36 < sin 0.6): THEN the angles are attitude_from_directions' to rounding,
    const AttitudeSetpoint e = attitude_from_directions(Path::u(t).x(), Path::u(t).y(), Path::psi(t), 0.6);
    EXPECT_FALSE(a.clamped);
    EXPECT_NEAR(a.angle.x(), e.roll_rad, 1e-14);
    EXPECT_NEAR(a.angle.y(), e.pitch_rad, 1e-14);
    // AND the rates and accelerations are central differences of the angles and rates: truncation h²/6 times
    // a third derivative of a few rad/s³ at most (the yaw swing's 3.14 rad/s turns a 0.36 tilt), ≈ 1e-11 with
    // h = 1e-5, rounding 1e-16/h ≈ 1e-11; 1e-7 fails any wrong term (each is O(0.1) or more here).
    const double h = 1e-5;
    const AttitudeTrajectory before = Path::at(t - h), after = Path::at(t + h);
    EXPECT_LT(((after.angle - before.angle) / (2 * h) - a.rate).norm(), 1e-7) << "t=" << t;
    EXPECT_LT(((after.rate - before.rate) / (2 * h) - a.acceleration).norm(), 1e-7) << "t=" << t;
  }
}

TEST(YawTracking, AtRestTheRatesComeFromTheYawAloneAndADirectionBeyondTheDiskIsScaledOntoIt) {
  // GIVEN a fixed inertial direction and a vehicle yawing at 2 rad/s: THEN the roll and pitch setpoints
  // turn with it (zero u̇) such that the inertial direction stays put: u = Rz(ψ)(cφ sθ, −sφ).
  const Eigen::Vector2d u(0.2, 0.0);
  const AttitudeTrajectory a = attitude_trajectory_from_directions(u, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                                                   std::numbers::pi / 2, 2.0, 0.0, 0.6);
  // At ψ = π/2 the x direction is the body's −y: roll φ = asin(0.2), pitch 0; the pitch turns at
  // ψ̇·0.2/(cφ cθ) as the direction moves onto the body's x axis.
  EXPECT_NEAR(a.angle.x(), std::asin(0.2), 1e-15);
  EXPECT_NEAR(a.angle.y(), 0.0, 1e-15);
  EXPECT_NEAR(a.rate.x(), 0.0, 1e-15);
  EXPECT_NEAR(a.rate.y(), -2.0 * 0.2 / std::cos(std::asin(0.2)), 1e-14);
  // A direction twice the disk's radius is scaled onto it, and flagged.
  const AttitudeTrajectory c = attitude_trajectory_from_directions(Eigen::Vector2d(2 * std::sin(0.6), 0), Eigen::Vector2d::Zero(),
                                                                   Eigen::Vector2d::Zero(), 0.0, 0.0, 0.0, 0.6);
  EXPECT_TRUE(c.clamped);
  EXPECT_NEAR(c.angle.y(), 0.6, 1e-14);
}

TEST(YawTracking, TheFirmwareCoreRefusesTheInnerUpdateByName) {
  // The core inverts eq. 34 once per MPC step: `quadtrack export` (through core_params) must refuse inner.
  OuterParams outer;
  for (const auto& [update, name] : {std::pair{AttitudeUpdate::inner, "inner:"}, std::pair{AttitudeUpdate::inner_feedforward, "inner_feedforward:"}}) {
    outer.attitude_update = update;
    try {
      core_params(VehicleParams{}, InnerParams{}, outer, std::nullopt);
      FAIL() << "core_params accepted attitude_update = " << name;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("controller.outer.attitude_update = ") + name), std::string::npos) << e.what();
    }
  }
  outer.attitude_update = AttitudeUpdate::mpc;
  EXPECT_NO_THROW(core_params(VehicleParams{}, InnerParams{}, outer, std::nullopt));
}

// The float32 build of the core's law refuses the inner update at load, and the error is the key's own, at
// its line in the file: it was reported as controller.inner at the inner section's line.
TEST(YawTracking, TheFloat32LawRefusesTheInnerUpdateAtItsKeysLine) {
  const std::string text = "name: t\n"
                           "reference: {type: hover, position_m: [0, 0, 1]}\n"
                           "controller:\n"
                           "  type: underactuated_hinf_f32\n"
                           "  inner: {rate_hz: 1000}\n"
                           "  outer:\n"
                           "    attitude_update: inner\n";
  try {
    load_scenario_text(text, "t.yaml");
    FAIL() << "underactuated_hinf_f32 accepted attitude_update: inner";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("t.yaml:7:", 0), 0u) << what;  // line 7: attitude_update's
    EXPECT_NE(what.find("controller.outer.attitude_update = inner"), std::string::npos) << what;
  }
}

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

double position_rmse(const RunOutput& r) {
  return std::sqrt(r.metrics.rmse[0] * r.metrics.rmse[0] + r.metrics.rmse[1] * r.metrics.rmse[1] +
                   r.metrics.rmse[2] * r.metrics.rmse[2]);
}

TEST(YawTracking, TheDefaultFliesThePaperHelixAsThePaperPageShowsIt) {
  // GIVEN the paper's helix as its file says (attitude_update not written: the default, mpc)
  const RunOutput r = run_scenario(load_scenario(kScenarios + "paper_helix.yaml"));
  ASSERT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
  // THEN each ISE is docs/RESULTS.md's ω3 = 9 column to its printed 4 digits: the default is the law the
  // paper's pages were made with (a change of the law by more than rounding in the 4th digit fails).
  std::ifstream page(QUADTRACK_SOURCE_DIR "/docs/RESULTS.md");
  ASSERT_TRUE(page) << "docs/RESULTS.md";
  const char* const states[6] = {"x", "y", "z", "phi", "theta", "psi"};
  int found = 0;
  for (std::string line; std::getline(page, line) && found < 6;) {
    for (int i = 0; i < 6; ++i) {
      const std::string unit = i < 3 ? "m²·s" : "rad²·s";
      const std::string head = "| ISE [" + unit + "] | " + states[i] + " | ";
      if (line.rfind(head, 0) != 0) continue;
      const std::string printed = line.substr(head.size(), line.find(" |", head.size()) - head.size());
      char mine[32];
      std::snprintf(mine, sizeof mine, "%.4g", r.metrics.ise[static_cast<std::size_t>(i)]);
      EXPECT_EQ(printed, mine) << states[i];
      ++found;
    }
  }
  EXPECT_EQ(found, 6) << "the helix's ISE rows were not found in docs/RESULTS.md";
}

TEST(YawTracking, TheInnerUpdateRemovesWhatTheYawSwingCostsThePaperCascade) {
  // GIVEN RotorPy's yaw-swinging circle (±72° at 2.5 rad/s) on the hummingbird, as `design --write` leaves
  // it (designed weights; its outer settings replaced: the paper's U1d, no drag feedforward, and each
  // attitude update), 5 s scored after 2 s
  Scenario s = load_scenario(kScenarios + "rotorpy_yaw_circle.yaml", {"duration_s=5", "metrics.window_s=[2, 5]"});
  const Scenario designed = design_weights_report(s, WeightDesignOptions{}).designed;
  ASSERT_EQ(designed.outer.attitude_update, AttitudeUpdate::inner_feedforward);
  const auto fly = [&](AttitudeUpdate update, bool swing) {
    Scenario v = designed;
    v.outer.attitude_update = update;
    v.outer.reference_thrust = ReferenceThrust::hover;
    v.outer.drag_feedforward = false;
    if (!swing) v.reference.yaw_swing_rad = 0.0;
    const RunOutput r = run_scenario(v, Record::none);
    EXPECT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
    return position_rmse(r);
  };
  const double paper = fly(AttitudeUpdate::mpc, true), inner = fly(AttitudeUpdate::inner, true);
  const double inner_still = fly(AttitudeUpdate::inner, false);
  // THEN the inner update at least halves the paper cascade's error (measured: 110 mm against 335 mm, a
  // ratio of 0.33; 0.5 fails if the fix is lost, since the paper's update with the swing is 3.1 times
  // its own error without it)
  EXPECT_LT(inner, 0.5 * paper) << "inner " << inner << " m, mpc " << paper << " m";
  // AND with it the swing costs at most 15 % over the same run with the yaw held (measured 3.6 %: 110 mm
  // against 106 mm; the paper's update: +214 %)
  EXPECT_LT(inner, 1.15 * inner_still) << "inner " << inner << " m, without the swing " << inner_still << " m";
}


// A tilted, climbing circle of radius `a` with every derivative analytic to snap: (a cos wt, a sin wt,
// az sin wz t) and its k-th derivatives.
Setpoint climbing_circle(double t, double a) {
  Setpoint r;
  const double w = 1.7, wz = 2.3, az = 0.6;
  for (int k = 0; k < 5; ++k) {
    const double c = std::pow(w, k), cz = std::pow(wz, k);
    const Eigen::Vector3d v(a * c * std::cos(w * t + k * std::numbers::pi / 2), a * c * std::sin(w * t + k * std::numbers::pi / 2),
                            az * cz * std::sin(wz * t + k * std::numbers::pi / 2));
    (k == 0 ? r.position_m : k == 1 ? r.velocity_mps : k == 2 ? r.acceleration_mps2 : k == 3 ? r.jerk_mps3 : r.snap_mps4) = v;
  }
  return r;
}

TEST(YawTracking, ReferenceDirectionsAreEq35AndTheirTimeDerivatives) {
  // GIVEN a setpoint path with every derivative analytic to snap (a tilted, climbing circle whose
  // vertical acceleration moves: D = g + z̈ varies, so the quotient rule's j_z and σ_z terms matter)
  const auto at = [](double t) { return climbing_circle(t, 0.8); };
  const VehicleParams nominal;
  for (double t : {0.0, 0.4, 1.1, 2.6}) {
    const DirectionTrajectory d = reference_directions(at(t), nominal.gravity_mps2);
    // THEN u is eq. 35's u_d as the MPC forms it, to rounding,
    const VirtualReference v = virtual_reference(at(t), nominal);
    EXPECT_NEAR(d.u.x(), v.u_x, 1e-15);
    EXPECT_NEAR(d.u.y(), v.u_y, 1e-15);
    // AND u̇, ü are central differences of u and u̇ along the path: truncation h²/6 · (a third derivative
    // of order w³ ≈ 5) ≈ 1e-10 with h = 1e-5, rounding 1e-16/h ≈ 1e-11; 1e-7 fails a dropped or wrong
    // term (each is O(0.01) or more here: j_z/D² · ä_xy ≈ 1.4 · 2.3 / 96 ≈ 0.03).
    const double h = 1e-5;
    const DirectionTrajectory before = reference_directions(at(t - h), nominal.gravity_mps2),
                              after = reference_directions(at(t + h), nominal.gravity_mps2);
    EXPECT_LT(((after.u - before.u) / (2 * h) - d.u_dot).norm(), 1e-7) << "t=" << t;
    EXPECT_LT(((after.u_dot - before.u_dot) / (2 * h) - d.u_ddot).norm(), 1e-7) << "t=" << t;
  }
  // AND a setpoint in free fall (g + z̈ = 0) gives no direction: NaN, which the cascade's update rejects
  Setpoint fall;
  fall.acceleration_mps2.z() = -nominal.gravity_mps2;
  EXPECT_TRUE(std::isnan(reference_directions(fall, nominal.gravity_mps2).u.x()));
}

TEST(YawTracking, TheFeedforwardAtTheInnerRateRemovesTheCircleLagWithoutAerodynamics) {
  // GIVEN the designed yaw-swinging circle as above, aerodynamics off (the scenario's default), 5 s scored after 2 s
  Scenario s = load_scenario(kScenarios + "rotorpy_yaw_circle.yaml", {"duration_s=5", "metrics.window_s=[2, 5]"});
  const Scenario designed = design_weights_report(s, WeightDesignOptions{}).designed;
  const auto fly = [&](AttitudeUpdate update) {
    Scenario v = designed;
    v.outer.attitude_update = update;
    const RunOutput r = run_scenario(v, Record::none);
    EXPECT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
    return position_rmse(r);
  };
  const double inner = fly(AttitudeUpdate::inner), feedforward = fly(AttitudeUpdate::inner_feedforward);
  // THEN evaluating eq. 35's feedforward at every inner step (only the MPC's correction prefiltered) cuts
  // the error at least by half: the lag of the prefiltered feedforward (2/ω + Δt/2 ≈ 0.25 s on a 0.2 Hz
  // circle) is what `inner` keeps (full 10 s run: 118 mm against 22 mm, docs/YAW_TRACKING.md). 0.5 fails
  // if the feedforward goes back through the prefilter (then the two runs are the same).
  EXPECT_LT(feedforward, 0.5 * inner) << "inner_feedforward " << feedforward << " m, inner " << inner << " m";
}


TEST(YawTracking, CompareFliesTheBaselineAsItsOwnFileWouldWhateverTheCascadesOwnSettings) {
  // GIVEN the paper's circle read as `compare` reads it (every controller's section) with the paper
  // cascade's own keys set: attitude_update and schedule, which the schema gives to it alone
  const std::string f = kScenarios + "paper_circle.yaml";
  Scenario mine = load_scenario(f, {"controller.outer.attitude_update=inner", "controller.outer.schedule=spread",
                                    "duration_s=3"}, true);
  Scenario plain = load_scenario(f, {"duration_s=3"}, true);
  mine.controller = plain.controller = "fully_actuated_hinf_mpcxyz";
  // WHEN the baseline flies both
  // THEN it flies (it refused spread before) and exactly as without them: they are not its keys
  RunOutput a, b;
  ASSERT_NO_THROW(a = run_scenario(mine, Record::none));
  b = run_scenario(plain, Record::none);
  EXPECT_EQ(a.sim.status.code, ExitCode::ok) << a.sim.status.reason;
  for (std::size_t i = 0; i < a.metrics.ise.size(); ++i) EXPECT_EQ(a.metrics.ise[i], b.metrics.ise[i]) << i;
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

// The thrust direction and vertical component of R(φ, θ, ψ)·e_z.
Eigen::Vector3d body_z(double phi, double theta, double psi) {
  const double cf = std::cos(phi), sf = std::sin(phi), ct = std::cos(theta), st = std::sin(theta), cp = std::cos(psi),
               sp = std::sin(psi);
  return {cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct};
}

TEST(ReferenceThrust, TiltedIsTheThrustTheAccelerationNeedsAndEq34GivesItsAttitude) {
  // GIVEN reference accelerations up to 0.9 g sideways, climbing and sinking, at several yaws
  const VehicleParams nominal;  // Table 1: m = 0.74 kg, g = 9.81
  const double m = nominal.mass_kg, g = nominal.gravity_mps2;
  int hover_misses = 0;
  for (const Eigen::Vector3d& a : {Eigen::Vector3d(3.0, 0.0, 0.0), Eigen::Vector3d(-2.0, 5.0, 1.5), Eigen::Vector3d(4.0, -4.0, -2.0),
                                  Eigen::Vector3d(4.0, 1.0, 4.0)}) {
    for (const double psi : {0.0, 0.7, -2.4}) {
      Setpoint r;
      r.acceleration_mps2 = a;
      for (const ReferenceThrust mode : {ReferenceThrust::tilted, ReferenceThrust::hover}) {
        const VirtualReference v = virtual_reference(r, nominal, mode);
        const AttitudeSetpoint at = attitude_from_directions(v.u_x, v.u_y, psi, 1.5);
        ASSERT_FALSE(at.clamped);
        // WHEN the vehicle flies the attitude eq. 34 gives for (u_xd, u_yd), with the thrust the altitude law
        // gives it there (its vertical component m(g + z̈_d): U1 = m(g + z̈_d)/(cφ cθ))
        const Eigen::Vector3d b3 = body_z(at.roll_rad, at.pitch_rad, psi);
        const double thrust = m * (g + a.z()) / b3.z();
        const Eigen::Vector3d flown = b3 * (thrust / m) - Eigen::Vector3d(0, 0, g);
        if (mode == ReferenceThrust::tilted) {
          // THEN with the tilted U1d its acceleration is the reference's on every axis, to rounding (1e-12
          // on accelerations of order 10 m/s²: asin, sin and cos in series), and U1d is that thrust, so that
          // the MPC's input gain U1d/m is the one the vehicle flies
          EXPECT_LT((flown - a).norm(), 1e-12) << a.transpose() << " psi " << psi;
          EXPECT_NEAR(v.thrust_n, thrust, 1e-12);
          EXPECT_NEAR(v.thrust_n, m * (a + Eigen::Vector3d(0, 0, g)).norm(), 1e-12);
        } else {
          // AND with the paper's hover U1d it flies the reference's horizontal acceleration over cφ cθ (the
          // cosine of the tilt): too large by more than 1 % wherever the tilt passes 0.15 rad
          EXPECT_LT((flown.head<2>() - a.head<2>() / b3.z()).norm(), 1e-12);
          hover_misses += (flown - a).norm() > 0.01 * a.head<2>().norm();
        }
      }
    }
  }
  EXPECT_EQ(hover_misses, 12) << "every case here tilts more than 0.15 rad";
  // AND at zero acceleration the two are the same thrust, to the bit: the paper's hover is both
  const Setpoint still;
  EXPECT_EQ(virtual_reference(still, nominal, ReferenceThrust::tilted).thrust_n, virtual_reference(still, nominal).thrust_n);
}

TEST(ReferenceThrust, TiltedDirectionsAndTheirTimeDerivatives) {
  // GIVEN a setpoint path with every derivative analytic to snap, its vertical acceleration moving (so that
  // ṅ and n̈ have z terms as well as horizontal ones)
  const auto at = [](double t) { return climbing_circle(t, 1.6); };
  const VehicleParams nominal;
  const double g = nominal.gravity_mps2;
  for (double t : {0.0, 0.4, 1.1, 2.6}) {
    const DirectionTrajectory d = reference_directions(at(t), g, ReferenceThrust::tilted);
    // THEN u is the tilted virtual vehicle's (u_xd, u_yd), to rounding,
    const VirtualReference v = virtual_reference(at(t), nominal, ReferenceThrust::tilted);
    EXPECT_NEAR(d.u.x(), v.u_x, 1e-15);
    EXPECT_NEAR(d.u.y(), v.u_y, 1e-15);
    // AND u̇, ü are central differences of u and u̇ along the path (h = 1e-5: truncation ≈ 1e-10, rounding
    // ≈ 1e-11; 1e-7 fails a dropped ṅ or n̈ term, each O(0.01) or more here)
    const double h = 1e-5;
    const DirectionTrajectory before = reference_directions(at(t - h), g, ReferenceThrust::tilted),
                              after = reference_directions(at(t + h), g, ReferenceThrust::tilted);
    EXPECT_LT(((after.u - before.u) / (2 * h) - d.u_dot).norm(), 1e-7) << "t=" << t;
    EXPECT_LT(((after.u_dot - before.u_dot) / (2 * h) - d.u_ddot).norm(), 1e-7) << "t=" << t;
    // AND it differs from the hover quotient's by more than the tolerance (the test can tell them apart)
    EXPECT_GT((reference_directions(at(t), g).u - d.u).norm(), 1e-3) << "t=" << t;
  }
  // AND a reference that needs no upward thrust gives no direction: NaN, which the cascade's update rejects
  Setpoint fall;
  fall.acceleration_mps2 = Eigen::Vector3d(2.0, 0.0, -g);
  EXPECT_TRUE(std::isnan(reference_directions(fall, g, ReferenceThrust::tilted).u.x()));
}

TEST(ReferenceThrust, TheKeyReachesTheControllerAndTheCoreRefusesIt) {
  // GIVEN the paper's helix (it accelerates), flown with each reference thrust for 3 s
  const auto fly = [](const char* mode) {
    const Scenario s = load_scenario(kScenarios + "paper_helix.yaml",
                                     {"duration_s=3", std::string("controller.outer.reference_thrust=") + mode});
    const RunOutput r = run_scenario(s, Record::none);
    EXPECT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
    return position_rmse(r);
  };
  // THEN the tilted thrust flies another run than the paper's (the key reaches the MPC and the feedforward),
  const double hover = fly("hover"), tilted = fly("tilted");
  EXPECT_NE(hover, tilted);
  // AND hover is the default: a file without the key flies the paper's run to the bit
  const Scenario plain = load_scenario(kScenarios + "paper_helix.yaml", {"duration_s=3"});
  EXPECT_EQ(position_rmse(run_scenario(plain, Record::none)), hover);
  // (the firmware core's refusal of tilted: DragFeedforward.TheFirmwareCoreRefusesEachOuterSettingItLacksInOneMessage)
}

}  // namespace
}  // namespace quadtrack
