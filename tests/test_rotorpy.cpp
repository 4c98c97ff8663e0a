// The presets taken from RotorPy, flown open loop beside RotorPy's own vehicle model: the fixture
// tests/data/rotorpy/open_loop.json is RotorPy's `Multirotor._s_dot_fn` integrated by a fixed 1 ms RK4
// (tools/rotorpy_fixture.py, at the RotorPy commit the fixture names). The same RK4 on quadtrack's plant,
// built from the preset through the scenario loader, must land on the same positions and attitudes: that
// checks mass, inertia, k_F, k_M, the rotor table (numbering, geometry, spin), the motor lag and, with
// aerodynamics on, every aero term and its reaction to wind.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/scenario_loader.hpp"
#include "math/rotations.hpp"
#include "model/plant.hpp"
#include "sim/simulator.hpp"

using namespace quadtrack;

namespace {

nlohmann::json fixture() {
  std::ifstream in(std::string(QUADTRACK_SOURCE_DIR) + "/tests/data/rotorpy/open_loop.json");
  return nlohmann::json::parse(in);
}

std::array<double, 4> factors(const nlohmann::json& profile, int k, double dt) {
  std::array<double, 4> f{1, 1, 1, 1};
  if (profile["type"] == "step") {
    for (const nlohmann::json& s : profile["steps"])
      if (k >= s["from"].get<int>())
        for (int i = 0; i < 4; ++i) f[i] = s["factors"][i].get<double>();
    return f;
  }
  const double t = k * dt;
  for (int i = 0; i < 4; ++i)
    f[i] = 1.0 + profile["amplitude"][i].get<double>() *
                     std::sin(2.0 * std::numbers::pi * profile["frequency_hz"][i].get<double>() * t +
                              profile["phase_rad"][i].get<double>());
  return f;
}

struct Gap {
  double position_m = 0;
  double attitude = 0;  ///< |q − q_RotorPy|
};

Gap fly(const nlohmann::json& c, double dt, int steps, bool flip_spin = false) {
  Scenario s = load_scenario_text("name: rotorpy\nduration_s: 2\nvehicle: {preset: " + c["preset"].get<std::string>() +
                                            ", aero: {enabled: " + (c["aero"].get<bool>() ? "true" : "false") +
                                            "}}\nreference: {type: hover}\n",
                                        "rotorpy");
  if (flip_spin)
    for (RotorSpec& r : s.plant.actuator.rotors) r.direction = -r.direction;
  const QuadrotorPlant plant(s.plant_params());
  const double hover = c["hover_radps"].get<double>();
  PlantVector x = PlantVector::Zero();
  for (int i = 0; i < 3; ++i) x[3 + i] = c["initial_velocity_mps"][i].get<double>();
  x[6] = 1.0;
  x.segment<4>(13).setConstant(hover);  // the speed model's motor states are rotor speeds
  const Vector3d wind(c["wind_mps"][0].get<double>(), c["wind_mps"][1].get<double>(), c["wind_mps"][2].get<double>());
  const nlohmann::json& rows = c["rows"];
  const int every = static_cast<int>(std::lround(rows[1][0].get<double>() / dt));
  Gap gap;
  std::size_t row = 0;
  for (int k = 0;; ++k) {
    if (k % every == 0) {
      const nlohmann::json& r = rows[row++];
      gap.position_m = std::max(gap.position_m, (x.segment<3>(0) - Vector3d(r[1], r[2], r[3])).norm());
      gap.attitude = std::max(gap.attitude, (x.segment<4>(6) - Vector4d(r[4], r[5], r[6], r[7])).norm());
    }
    if (k == steps) break;
    ActuatorCommand u;
    const std::array<double, 4> f = factors(c["profile"], k, dt);
    for (int i = 0; i < 4; ++i) {
      const double w = hover * f[i];
      u.rotor_thrust_cmd_n[i] = plant.actuator().rotors()[i].thrust_coefficient * w * w;
    }
    const auto deriv = [&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero(), wind); };
    x = rk4_step(deriv, k * dt, x, dt);
    QuadrotorPlant::normalize(x);
  }
  EXPECT_EQ(row, rows.size());
  return gap;
}

}  // namespace

TEST(RotorPy, ThePresetsFlyAsRotorPysOwnModelOpenLoopWithAndWithoutAerodynamics) {
  const nlohmann::json fx = fixture();
  const double dt = fx["dt_s"].get<double>();
  const int steps = fx["steps"].get<int>();
  ASSERT_EQ(fx["cases"].size(), 12u);
  Gap worst;
  for (const nlohmann::json& c : fx["cases"]) {
    SCOPED_TRACE(c["preset"].get<std::string>() + (c["aero"].get<bool>() ? " aero on, " : " aero off, ") +
                 c["profile"]["type"].get<std::string>());
    const Gap gap = fly(c, dt, steps);
    worst.position_m = std::max(worst.position_m, gap.position_m);
    worst.attitude = std::max(worst.attitude, gap.attitude);
    // The two sides evaluate the same equations in a different order (quaternions w-first here,
    // x-first there; the aero sums grouped differently): rounding of 1e-16 per operation, grown over
    // 2000 steps of a tumbling vehicle that has travelled metres. 1e-9 m and 1e-9 is the bar; the
    // largest gap measured is 3.6e-14 m and 6.5e-15 (printed below), so the bar leaves room for another
    // compiler's rounding and still catches any change of a coefficient in its 6th digit.
    EXPECT_LT(gap.position_m, 1e-9);
    EXPECT_LT(gap.attitude, 1e-9);
  }
  std::printf("largest gap to RotorPy over the 12 flights: %.3g m, %.3g in the quaternion\n", worst.position_m, worst.attitude);
}

TEST(RotorPy, WithTheSpinReversedEveryPresetMissesTheFixture) {
  // The neighbourhood of the check above: each preset with its spin directions flipped (the yaw of the
  // presets as shipped before the rotor table) misses RotorPy's flight by far more than the bar, so the
  // fixture test can fail.
  const nlohmann::json fx = fixture();
  for (const nlohmann::json& c : fx["cases"]) {
    SCOPED_TRACE(c["preset"].get<std::string>());
    EXPECT_GT(fly(c, fx["dt_s"].get<double>(), fx["steps"].get<int>(), true).position_m, 1e-2);
  }
}

namespace {

PlantParams aero_plant(ActuatorParams actuator) {
  VehicleParams v;
  v.mass_kg = 0.5;
  v.inertia_kgm2 = Vector3d(3.65e-3, 3.68e-3, 7.03e-3);
  v.aero.enabled = true;
  v.aero.parasitic_drag = Vector3d(0.005, 0.005, 0.01);
  return PlantParams::from_nominal(v, 1.0, 1.0, Vector3d::Zero(), actuator);
}

}  // namespace

TEST(Aero, ParasiticDragOpposesTheAirspeedAndRotorDragTheHubsAirspeed) {
  const Scenario s = load_scenario_text("name: a\nduration_s: 1\nvehicle: {preset: hummingbird, aero: {enabled: true}}\n"
                                        "reference: {type: hover}\n", "a");
  const QuadrotorPlant plant(s.plant_params());
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-5, 5), a(-1.5, 1.5);
  for (int trial = 0; trial < 200; ++trial) {
    PlantVector x = PlantVector::Zero();
    const Eigen::Quaterniond q = quaternion_from_euler(Vector3d(a(gen), a(gen), 2 * a(gen)));
    x.segment<4>(6) << q.w(), q.x(), q.y(), q.z();
    x.segment<3>(3) = Vector3d(u(gen), u(gen), u(gen));
    const Vector3d wind(u(gen), u(gen), u(gen));
    x.segment<4>(13).setConstant(400.0 + 50 * u(gen));
    Vector3d force, moment;
    plant.aero_wrench(x, ActuatorCommand{}, wind, force, moment);  // no body rate: every hub sees v_a
    const Vector3d va = q.toRotationMatrix().transpose() * (x.segment<3>(3) - wind);
    // Dissipative: the aerodynamic force never pushes along the airspeed, beyond the translational lift
    // (which acts along z_B and may, by design, do work). Rounding of a 1e-2 N force: 1e-12 slack.
    Vector3d no_lift = force;
    no_lift.z() -= 4 * 3.39e-3 * (va.x() * va.x() + va.y() * va.y());
    EXPECT_LT(no_lift.dot(va), 1e-12);
    EXPECT_LT(Vector3d(no_lift.x(), no_lift.y(), 0).dot(va), 1e-12);
  }
}

TEST(Aero, AFallingVehicleReachesTheTerminalVelocityOfItsClosedForm) {
  // Wrench mode with no thrust, level: m g = c_Dz v² gives v_t = sqrt(m g / c_Dz) = 22.15 m/s, reached
  // with a time constant of about v_t / g = 2.3 s; 40 s is 17 of them.
  ActuatorParams act;
  act.thrust_min_n = 0.0;
  const PlantParams p = aero_plant(act);
  const QuadrotorPlant plant(p);
  PlantVector x = PlantVector::Zero();
  x[6] = 1.0;
  ActuatorCommand u;  // U1 = 0, no torque
  for (int k = 0; k < 40000; ++k) {
    x = rk4_step([&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero()); }, 0.0, x, 1e-3);
    QuadrotorPlant::normalize(x);
  }
  const double v_t = std::sqrt(p.mass_kg * p.gravity_mps2 / p.aero.parasitic_drag.z());
  // tanh approach: the remaining gap after 17 time constants is ~e^-34; RK4 at 1 ms is exact to 1e-12.
  EXPECT_NEAR(x[5], -v_t, 1e-9 * v_t);
  EXPECT_NEAR(x[3], 0.0, 1e-12);
}

TEST(Aero, AHoveringVehicleDriftsWithTheWindUntilItsAirspeedIsZero) {
  // Thrust = weight, level, a steady 3 m/s wind along x: the drag accelerates the vehicle until it moves
  // with the air, along the closed form of m v̇ = c (w − v)²; after 20 s it is still 1.9 m/s short of w (v = 1.125 m/s),
  // so the check is the closed form itself, not only the limit.
  ActuatorParams act;
  const PlantParams p = aero_plant(act);
  const QuadrotorPlant plant(p);
  PlantVector x = PlantVector::Zero();
  x[6] = 1.0;
  ActuatorCommand u;
  u.thrust_n = p.mass_kg * p.gravity_mps2;
  const Vector3d wind(3.0, 0.0, 0.0);
  const double T = 20.0;
  for (int k = 0; k < 20000; ++k)
    x = rk4_step([&](double, const PlantVector& v) { return plant.derivative(v, u, Vector6d::Zero(), wind); }, 0.0, x, 1e-3);
  // m v̇ = c (w − v)²: 1/(w − v) − 1/w = c t / m.
  const double c = p.aero.parasitic_drag.x(), w = wind.x();
  const double v = w - 1.0 / (1.0 / w + c * T / p.mass_kg);
  EXPECT_NEAR(x[3], v, 1e-9);
  EXPECT_NEAR(x[5], 0.0, 1e-12);  // no vertical force from a horizontal airspeed on a level body
}

TEST(Aero, ClimbingThroughTheInducedInflowCostsThrustAndTranslatingCostsRotorDrag) {
  // The speed model at hover speed: a climb rate v_z cuts each rotor's thrust by k_z ω v_z, and a
  // horizontal speed v_x drags each hub by −k_d ω v_x (and adds k_h v_x² of translational lift).
  const Scenario s = load_scenario_text("name: a\nduration_s: 1\nvehicle: {preset: hummingbird, aero: {enabled: true, "
                                        "parasitic_drag_n_s2_per_m2: [0, 0, 0]}}\nreference: {type: hover}\n", "a");
  const QuadrotorPlant plant(s.plant_params());
  const AeroParams& a = s.vehicle.aero;
  PlantVector x = PlantVector::Zero();
  x[6] = 1.0;
  const double w = 470.0;
  x.segment<4>(13).setConstant(w);
  Vector3d force, moment;
  x[5] = 2.0;
  plant.aero_wrench(x, ActuatorCommand{}, Vector3d::Zero(), force, moment);
  EXPECT_NEAR(force.z(), -4 * a.induced_inflow * w * 2.0, 1e-15);  // exact up to rounding of four terms
  EXPECT_NEAR(force.head<2>().norm(), 0.0, 1e-15);
  EXPECT_NEAR(moment.norm(), 0.0, 1e-15);  // symmetric hubs: the moments cancel
  x[5] = 0.0;
  x[3] = 3.0;
  plant.aero_wrench(x, ActuatorCommand{}, Vector3d::Zero(), force, moment);
  EXPECT_NEAR(force.x(), -4 * a.rotor_drag * w * 3.0, 1e-15);
  EXPECT_NEAR(force.z(), 4 * a.translational_lift * 9.0, 1e-14);
}
