// Rotor-level flight: the allocator gives up yaw first, the paper's controllers limit their requests to
// the rotors' authority before mixing, and no integrator grows while its channel is saturated.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "control/cascade.hpp"
#include "control/controller.hpp"
#include "control/cascade_pid.hpp"
#include "control/geometric_se3.hpp"
#include "control/yaw_braking.hpp"
#include "experiments/controllers.hpp"
#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"
#include "math/rotations.hpp"
#include "model/actuator.hpp"
#include "model/lagrangian.hpp"
#include "model/presets.hpp"
#include "sim/simulator.hpp"
#include "trajectory/reference.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

ActuatorParams rotors(RotorLayout layout) {
  ActuatorParams p;
  p.mode = ActuatorMode::rotors;
  p.layout = layout;
  p.rotor_thrust_max_n = 5.0;
  p.drag_to_thrust_m = 0.016;
  return p;
}

TEST(Saturation, ASaturatedYawLeavesTheAchievedRollAndPitchTorquesAsCommanded) {
  // Hover thrust, a feasible roll/pitch torque and a yaw torque ten times the yaw authority
  // (c·min(U1, 20 − U1) = 0.116 N·m here): the mixer must cut yaw only.
  for (RotorLayout layout : {RotorLayout::x, RotorLayout::plus}) {
    const Actuator a(rotors(layout), 0.21);
    BodyCommand cmd{7.2594, Vector3d(0.3, -0.2, 1.2)};
    const ActuatorCommand out = a.command(cmd, Vector3d::Zero());
    EXPECT_TRUE(out.yaw_limited);
    EXPECT_FALSE(out.roll_pitch_limited);
    EXPECT_FALSE(out.thrust_limited);
    // 1e-12: exact up to the rounding of A·A⁻¹ on numbers of order 1.
    EXPECT_NEAR(out.torque_body_nm.x(), cmd.torque_nm.x(), 1e-12);
    EXPECT_NEAR(out.torque_body_nm.y(), cmd.torque_nm.y(), 1e-12);
    EXPECT_NEAR(out.thrust_n, cmd.thrust_n, 1e-12);
    EXPECT_LT(out.torque_body_nm.z(), 0.2 * cmd.torque_nm.z());
    EXPECT_GT(out.torque_body_nm.z(), 0.0);  // what is left of yaw keeps its sign
  }
}

TEST(Saturation, TheYawAuthorityIsWhatTheMixerGives) {
  // The controller-side authority formula against the mixer itself: a yaw request just inside it is
  // applied whole (relative margin 1e-6), one just outside is cut. Outside by 1e-4: the mixer takes an excess
  // below qt_core::kMixerRoundingShare of a rotor's range (5e-6 N here) as rounding, and 1e-4 of the
  // smallest room to a limit here (0.5 N per rotor at U1 = 2 N) is ten times that.
  const ActuatorParams p = rotors(RotorLayout::x);
  const RotorAuthority auth = *rotor_authority(p);
  const Actuator a(p, 0.21);
  for (double u1 : {2.0, 7.2594, 10.0, 15.0}) {
    const double m = auth.yaw_torque_max_nm(u1);
    EXPECT_FALSE(a.command({u1, Vector3d(0, 0, m * (1 - 1e-6))}, Vector3d::Zero()).yaw_limited) << u1;
    EXPECT_TRUE(a.command({u1, Vector3d(0, 0, m * (1 + 1e-4))}, Vector3d::Zero()).yaw_limited) << u1;
  }
  EXPECT_FALSE(rotor_authority(ActuatorParams{}).has_value());  // wrench mode: no authority, the paper's law
}

TEST(Saturation, LimitingTheYawDemandKeepsTheRollAndPitchAccelerationsTheLawAskedFor) {
  // Tilted (φ = 0.3, θ = −0.2): a request τ_η = M(η)·η̈_c with a huge ψ̈_c. W(η)⁻ᵀ would route part of it
  // into body roll and pitch. After the limit, M⁻¹τ_η must give back the same φ̈_c, θ̈_c, a smaller ψ̈_c,
  // and a body yaw torque within the authority.
  const Vector3d eta(0.3, -0.2, 1.0), J(0.004, 0.004, 0.0084);
  const Matrix3d M = inertia_matrix(eta, J);
  const Vector3d eta_ddot(2.0, -1.0, 500.0);
  GeneralizedForce gamma;
  gamma << 7.2594, M * eta_ddot;
  const RotorAuthority auth = *rotor_authority(rotors(RotorLayout::x));
  const LimitedRequest l = limit_to_rotor_authority(gamma, eta, Matrix3d(J.asDiagonal()), auth);
  ASSERT_TRUE(l.yaw_limited);
  const Vector3d after = M.ldlt().solve(Vector3d(l.generalized.tail<3>()));
  EXPECT_NEAR(after.x(), 2.0, 1e-9);  // 1e-9: an LDLT solve of a matrix with condition ~2
  EXPECT_NEAR(after.y(), -1.0, 1e-9);
  EXPECT_LT(std::abs(after.z()), 50.0);
  EXPECT_LE(std::abs(l.command.torque_nm.z()), auth.yaw_torque_max_nm(7.2594) * (1 + 1e-12));
  // The body command is the limited request seen through the estimate's W.
  const Vector3d tb = euler_rate_to_body_rate(eta).transpose().partialPivLu().solve(Vector3d(l.generalized.tail<3>()));
  EXPECT_LT((tb - l.command.torque_nm).norm(), 1e-12);
}

TEST(Saturation, ConditionalIntegrationNeverGrowsASaturatedIntegral) {
  EXPECT_EQ(integrate_conditionally(0.5, 1.0, 0.01, true), 0.5);     // would grow: held
  EXPECT_EQ(integrate_conditionally(0.5, -1.0, 0.01, true), 0.49);   // shrinks: allowed
  EXPECT_EQ(integrate_conditionally(0.0, 1.0, 0.01, true), 0.0);     // from zero any step grows
  EXPECT_EQ(integrate_conditionally(0.5, 1.0, 0.01, false), 0.51);   // unsaturated: plain Euler
}

/// Forwards to the paper's cascade and checks, at every update, that no integral on a channel the
/// cascade integrates conditionally grew, and that every allocator report reached those flags.
class IntegralProbe final : public Controller {
 public:
  explicit IntegralProbe(std::unique_ptr<Controller> c)
      : owner_(std::move(c)), c_(dynamic_cast<UnderactuatedHinfCascade*>(owner_.get())) {}
  void reset(const VehicleState& s, double t) override { c_->reset(s, t); }
  PreviewRequest preview_wanted(double t) const override { return c_->preview_wanted(t); }
  using Controller::update;
  ControlOutput update(const VehicleState& s, const Setpoint& sp, const SetpointPreview* p, double t) override {
    const std::array<bool, 4> sat = c_->saturated_channels();
    const bool outer_sat = c_->outer_saturated();
    const Vector4d before = c_->inner().error_integral();
    const Eigen::Vector2d outer_before = c_->outer().integral();
    const ControlOutput out = c_->update(s, sp, p, t);
    for (int i = 0; i < 4; ++i) {
      if (!sat[i]) continue;
      ++saturated_updates;
      if (std::abs(c_->inner().error_integral()[i]) > std::abs(before[i])) ++grew;
    }
    if (out.outer_updated && outer_sat) {
      ++saturated_updates;
      for (int i = 0; i < 2; ++i) grew += std::abs(c_->outer().integral()[i]) > std::abs(outer_before[i]);
    }
    return out;
  }
  void allocation_result(const AllocationFeedback& fb) override {
    c_->allocation_result(fb);
    const std::array<bool, 4>& sat = c_->saturated_channels();
    missed += (fb.thrust_limited && !sat[0]) + (fb.roll_pitch_limited && !(sat[1] && sat[2])) + (fb.yaw_limited && !sat[3]);
  }
  double period_s() const override { return c_->period_s(); }
  std::string name() const override { return c_->name(); }
  long saturated_updates = 0, grew = 0, missed = 0;

 private:
  std::unique_ptr<Controller> owner_;
  UnderactuatedHinfCascade* c_;
};

TEST(Saturation, NoIntegratorOfThePaperControllerGrowsWhileItsChannelIsSaturated) {
  // The helix on rotors from a 3.1 rad yaw error and a 0.3 rad roll error: yaw saturates for about a
  // second, roll/pitch during the first tenths.
  Scenario s = load_scenario(kScenarios + "rotor_helix.yaml");
  s.initial_state.euler_rad = Vector3d(0.3, 0.0, wrap_angle(s.reference.yaw_rad + 3.1));
  auto ctl = make_controller(s);
  ASSERT_NE(dynamic_cast<UnderactuatedHinfCascade*>(ctl.get()), nullptr);
  IntegralProbe probe(std::move(ctl));
  const auto ref = make_reference(s.reference);
  const SimResult r = simulate(QuadrotorPlant(s.plant_params()), probe, *ref, s.disturbances, s.initial_state, s.sim_config());
  ASSERT_EQ(r.status.code, ExitCode::ok) << r.status.reason;
  EXPECT_GT(probe.saturated_updates, 100);  // the check is not vacuous
  EXPECT_EQ(probe.grew, 0);
  EXPECT_EQ(probe.missed, 0);
}

TEST(Saturation, ThePaperControllerFliesEveryYawErrorOnRotors) {
  // docs/limitations.md's failing example (waypoints, yaw error 0.2 rad) and the shortest way round from ±3.1 rad,
  // both layouts: every run ends ok, and the yaw error is below 0.01 rad after 10 s.
  for (const char* file : {"rotor_waypoints.yaml", "rotor_helix.yaml"}) {
    for (RotorLayout layout : {RotorLayout::x, RotorLayout::plus}) {
      for (double yaw_error : {0.2, 3.1, -3.1}) {
        Scenario s = load_scenario(kScenarios + file);
        s.plant.actuator.layout = layout;
        s.initial_state.euler_rad.z() = wrap_angle(s.reference.yaw_rad + yaw_error);
        const RunOutput run = run_scenario(s, Record::log_rate);
        ASSERT_EQ(run.sim.status.code, ExitCode::ok) << file << " " << yaw_error << ": " << run.sim.status.reason;
        for (const Sample& x : run.sim.record)
          if (x.t >= 10.0) {
            ASSERT_LT(std::abs(wrap_angle(x.state.euler_rad.z() - x.euler_ref.z())), 0.01) << file << " t " << x.t;
          }
      }
    }
  }
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(Saturation, OnlyTheEulerAngleLawsReportTheSingularityTheirLawHas) {
  // The plant has no gimbal singularity (quaternion). The paper's two structures are written in ZYX
  // Euler angles and report |θ| = π/2 as their own failure; the field controllers compute with
  // rotation matrices and do not.
  VehicleState s;
  s.position_m = Vector3d(0, 0, 1);
  s.euler_rad = Vector3d(0.0, 1.5708, 0.0);  // just past π/2
  for (const std::string& c : controller_names()) {
    Scenario sc = load_scenario(kScenarios + "hover_steps.yaml");
    sc.controller = c;
    auto ctl = make_controller(sc);
    ctl->reset(VehicleState{}, 0.0);
    Setpoint sp;
    sp.position_m = Vector3d(0, 0, 1);
    const ControlOutput out = ctl->update(s, sp, 0.0);
    const bool euler_law = c == "underactuated_hinf" || c == "underactuated_hinf_f32" || c == "fully_actuated_hinf_mpcxyz";
    if (euler_law) {
      ASSERT_NE(out.law_failure, nullptr) << c;
      EXPECT_STREQ(out.law_failure, "|theta| reached pi/2") << c;
    } else {
      EXPECT_EQ(out.law_failure, nullptr) << c;
    }
  }
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

TEST(Saturation, TheCollectiveForATorqueIsTheLargestAtWhichTheTorqueMixesWhole) {
  // GIVEN quad450's rotors (its preset's arm) and roll/pitch torques the mixer must deliver whole
  const VehiclePreset& q = *find_vehicle_preset("quad450");
  const RotorAuthority a = *rotor_authority(q.actuator, q.vehicle.arm_length_m);
  const auto rotor_thrusts = [&](double u, const Eigen::Vector2d& t) {
    return Eigen::Vector4d(a.allocation_inverse * Eigen::Vector4d(u, t.x(), t.y(), 0.0));
  };
  const double mid = 0.5 * (a.thrust_min_n() + a.thrust_max_n());
  // No torque: every rotor reaches its maximum together, at the full collective.
  EXPECT_NEAR(a.collective_for_torque_n(Eigen::Vector2d::Zero()), a.thrust_max_n(), 1e-9 * a.thrust_max_n());
  for (const Eigen::Vector2d& t : {Eigen::Vector2d(0.8, -0.5), Eigen::Vector2d(-0.3, 0.0), Eigen::Vector2d(0.0, 1.1)}) {
    const double u = a.collective_for_torque_n(t);
    ASSERT_GT(u, mid) << t.transpose();  // these torques bind above the floor
    // THEN at u the most loaded rotor is exactly at its maximum (rounding of a 4×4 solve: 1e-9 N),
    double worst = -1e9;
    for (int i = 0; i < 4; ++i) worst = std::max(worst, rotor_thrusts(u, t)[i] - a.rotor_max_n[i]);
    EXPECT_NEAR(worst, 0.0, 1e-9) << t.transpose();
    // AND 1 mN more collective would push that rotor past it (the edge: u is the largest such collective)
    bool over = false;
    for (int i = 0; i < 4; ++i) over = over || rotor_thrusts(u + 1e-3, t)[i] > a.rotor_max_n[i];
    EXPECT_TRUE(over) << t.transpose();
  }
  // AND a torque no collective can mix whole is given the middle of the range, not less (cutting further
  // gains it nothing: the torque's share is then limited by the rotors' minimum as much as by their maximum)
  EXPECT_DOUBLE_EQ(a.collective_for_torque_n(Eigen::Vector2d(50.0, 0.0)), mid);
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

// The field baselines' yaw limit (control/yaw_braking.hpp). Its pieces: the split recomposes R_d with R_tilt
// carrying R_d's thrust axis; the rate limit is the braking law r² = 2 α d.
TEST(Saturation, TheYawBrakingSplitRecomposesTheDesiredAttitude) {
  const Matrix3d R = rotation_body_to_inertial(Vector3d(0.2, -0.1, 0.4));
  const Matrix3d R_d = rotation_body_to_inertial(Vector3d(-0.15, 0.25, 2.9));
  const TiltYawSplit s = split_tilt_yaw(R, R_d);
  // Rotations composed in double: a few ulps of 1 (1e-12 leaves three orders of margin).
  EXPECT_LT((s.R_tilt * rotation_about_z(s.yaw_rad) - R_d).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((s.R_tilt.col(2) - R_d.col(2)).norm(), 1e-12);
  // At α = 2 rad/s² a yaw error of 1 rad brakes from 2 rad/s: √(2·2·1).
  EXPECT_DOUBLE_EQ(yaw_braking_rate_limit(-1.0, 2.0), 2.0);
  EXPECT_EQ(yaw_braking_rate_limit(1.0, 0.0), 0.0);  // no authority: no yaw rate asked
}

}  // namespace
}  // namespace quadtrack
