// The drag feedforward (control/drag_feedforward.hpp): the nominal aerodynamics' force along the reference,
// fed forward by underactuated_hinf (controller.outer.drag_feedforward) and geometric_se3
// (controller.geometric_se3.drag_feedforward).
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "control/core_params.hpp"
#include "control/drag_feedforward.hpp"
#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"
#include "model/plant.hpp"

namespace quadtrack {
namespace {

const std::string kScenarios = QUADTRACK_SOURCE_DIR "/scenarios/";

double position_rmse(const RunOutput& r) {
  return std::sqrt(r.metrics.rmse[0] * r.metrics.rmse[0] + r.metrics.rmse[1] * r.metrics.rmse[1] +
                   r.metrics.rmse[2] * r.metrics.rmse[2]);
}

DragFeedforward feedforward_of(const Scenario& s) {
  return DragFeedforward(s.vehicle, s.plant.actuator.rotor_table(s.vehicle.arm_length_m));
}

TEST(DragFeedforward, IsThePlantsAerodynamicForceOnALevelVehicleAtTheReferencesVelocityAndThrust) {
  // GIVEN the hummingbird with RotorPy's aerodynamics (parasitic drag, rotor drag, induced inflow, lift)
  const Scenario s = load_scenario(kScenarios + "rotorpy_minsnap.yaml", {"vehicle.aero.enabled=true"});
  const QuadrotorPlant plant(s.plant_params());
  const DragFeedforward drag = feedforward_of(s);
  const double m = s.vehicle.mass_kg, g = s.vehicle.gravity_mps2;
  // AND a reference moving obliquely, yawed, accelerating straight up (so that a level vehicle is its
  // attitude exactly, and the tilt the model leaves out is not in the comparison)
  Setpoint r;
  r.velocity_mps = Vector3d(0.8, -0.5, 0.3);
  r.acceleration_mps2 = Vector3d(0, 0, 1.2);
  r.yaw_rad = 0.7;
  // WHEN the plant flies that state level at that yaw, each rotor giving a quarter of m‖ξ̈_d + g e_z‖, no body rates
  VehicleState v;
  v.velocity_mps = r.velocity_mps;
  v.euler_rad = Vector3d(0, 0, r.yaw_rad);
  const Vector4d share = Vector4d::Constant(m * (g + 1.2) / 4);
  PlantVector x = QuadrotorPlant::from_state(v, share);
  plant.set_rotor_thrust(x, share);  // the motor states are speeds in the speed model
  ActuatorCommand u;
  u.rotor_thrust_cmd_n = share;
  Vector3d force_body, moment_body;
  plant.aero_wrench(x, u, Vector3d::Zero(), force_body, moment_body);
  const Vector3d plant_force = QuadrotorPlant::attitude(x).toRotationMatrix() * force_body;
  // THEN the feedforward's force is the plant's: the same terms evaluated in another order, 1e-12 N
  // against a force of about 0.3 N (rounding is 1e-16 of it)
  EXPECT_LT((drag.force(r) - plant_force).norm(), 1e-12) << drag.force(r).transpose() << " vs " << plant_force.transpose();
  EXPECT_GT(plant_force.norm(), 0.1);  // and it is not a comparison of zeros
  // AND with the aerodynamics off it is nothing, and the setpoint is flown as given
  const Scenario off = load_scenario(kScenarios + "rotorpy_minsnap.yaml", {"vehicle.aero.enabled=false"});
  EXPECT_EQ(feedforward_of(off).force(r), Vector3d::Zero());
  const Setpoint same = feedforward_of(off).compensated(r);
  EXPECT_EQ(same.acceleration_mps2, r.acceleration_mps2);
}

/// A climbing circle of radius 1 m at 1.3 rad/s yawing at 0.4 rad/s, with every derivative analytic.
Setpoint circle(double t) {
  const double w = 1.3, c = std::cos(w * t), s = std::sin(w * t);
  Setpoint r;
  r.position_m = Vector3d(c, s, 0.2 * t);
  r.velocity_mps = Vector3d(-w * s, w * c, 0.2);
  r.acceleration_mps2 = Vector3d(-w * w * c, -w * w * s, 0);
  r.jerk_mps3 = Vector3d(w * w * w * s, -w * w * w * c, 0);
  r.snap_mps4 = Vector3d(w * w * w * w * c, w * w * w * w * s, 0);
  r.yaw_rad = 0.4 * t;
  r.yaw_rate_radps = 0.4;
  return r;
}

TEST(DragFeedforward, TheCompensatedJerkAndSnapAreTheTimeDerivativesOfTheCompensatedAcceleration) {
  const Scenario s = load_scenario(kScenarios + "rotorpy_minsnap.yaml", {"vehicle.aero.enabled=true"});
  const DragFeedforward drag = feedforward_of(s);
  for (const double t : {0.0, 0.9, 2.3}) {
    // GIVEN the compensated setpoint at t and, independently, at t ± δ of the analytic circle
    const double d = 1e-4;
    const Setpoint at = drag.compensated(circle(t)), before = drag.compensated(circle(t - d)), after = drag.compensated(circle(t + d));
    // THEN its jerk and snap are central differences of its acceleration and jerk: truncation δ²/6 times
    // the next derivative (a few m/s⁵ here) ≈ 1e-8, and the compensation's own differences (h = 1 ms
    // along the Taylor series) are exact to h² ≈ 1e-6 of D's fourth derivative; 1e-5 fails a missing
    // term (the drag's part of the jerk is ≈ 0.5 m/s³ on this circle)
    EXPECT_LT(((after.acceleration_mps2 - before.acceleration_mps2) / (2 * d) - at.jerk_mps3).norm(), 1e-5) << "t=" << t;
    EXPECT_LT(((after.jerk_mps3 - before.jerk_mps3) / (2 * d) - at.snap_mps4).norm(), 1e-5) << "t=" << t;
    EXPECT_GT((at.jerk_mps3 - circle(t).jerk_mps3).norm(), 0.1);  // the compensation is there to be checked
    // AND the position and velocity are the reference's: only what the thrust must do changes
    EXPECT_EQ(at.position_m, circle(t).position_m);
    EXPECT_EQ(at.velocity_mps, circle(t).velocity_mps);
  }
}

TEST(DragFeedforward, BothControllersTrackTheCircleWithTheDragTheyNoLongerLagBehind) {
  // GIVEN RotorPy's yaw circle with the aerodynamics on: the rotor drag, ≈ 0.3 N at the circle's 1.26 m/s,
  // turns with the velocity, which an integral (constant) cannot cancel
  const auto fly = [](const char* controller, const char* key, bool on, bool aero) {
    std::vector<std::string> sets = {"duration_s=6", "metrics.window_s=[2, 6]", std::string("controller.type=") + controller,
                                     std::string("vehicle.aero.enabled=") + (aero ? "true" : "false"),
                                     std::string(key) + "=" + (on ? "true" : "false")};
    if (std::string(controller) == "underactuated_hinf")
      sets.insert(sets.end(), {"controller.outer.attitude_update=inner_feedforward", "controller.outer.reference_thrust=tilted"});
    const RunOutput r = run_scenario(load_scenario(kScenarios + "rotorpy_yaw_circle.yaml", sets), Record::none);
    EXPECT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
    return position_rmse(r);
  };
  for (const auto& [controller, key] : {std::pair{"underactuated_hinf", "controller.outer.drag_feedforward"},
                                        std::pair{"geometric_se3", "controller.geometric_se3.drag_feedforward"}}) {
    // THEN the feedforward cuts the position RMSE by more than half (measured over these 6 s: 148 → 25 mm
    // and 96 → 36 mm; what remains is what the model leaves out, the tilt and the hubs' rates, and each
    // law's own tracking): a feedforward of the wrong sign doubles the error instead (checked by flipping it)
    const double without = fly(controller, key, false, true), with = fly(controller, key, true, true);
    EXPECT_LT(with, 0.5 * without) << controller << ": " << with << " m with, " << without << " m without";
    // AND with the aerodynamics off the key changes nothing, to the bit (the nominal model has no drag)
    EXPECT_EQ(fly(controller, key, true, false), fly(controller, key, false, false)) << controller;
  }
}

TEST(DragFeedforward, TheFirmwareCoreRefusesEachOuterSettingItLacksInOneMessage) {
  // The core flies the paper's outer loop: the rule's three settings for a preset are refused, each by
  // name, in one message that starts with the first (the loader reports it at that key's line).
  const auto refusal = [](bool update, bool tilted, bool drag) -> std::string {
    OuterParams outer;
    if (update) outer.attitude_update = AttitudeUpdate::inner_feedforward;
    if (tilted) outer.reference_thrust = ReferenceThrust::tilted;
    outer.drag_feedforward = drag;
    try {
      core_params(VehicleParams{}, InnerParams{}, outer, std::nullopt);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  const char* keys[] = {"controller.outer.attitude_update = inner_feedforward", "controller.outer.reference_thrust = tilted",
                        "controller.outer.drag_feedforward = true"};
  const std::string all = refusal(true, true, true);
  EXPECT_EQ(all.rfind(keys[0], 0), 0u) << all;
  for (const char* k : keys) EXPECT_NE(all.find(k), std::string::npos) << k << " not in: " << all;
  // AND each alone is refused naming only itself, and the paper's outer loop is accepted
  for (int i = 0; i < 3; ++i) {
    const std::string one = refusal(i == 0, i == 1, i == 2);
    for (int j = 0; j < 3; ++j) EXPECT_EQ(one.find(keys[j]) != std::string::npos, i == j) << one;
  }
  EXPECT_EQ(refusal(false, false, false), "");
}

}  // namespace
}  // namespace quadtrack
