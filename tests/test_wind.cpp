// Dryden turbulence against its analytic spectra, seeds, gusts, drag, and the sensor model.
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include "experiments/runner.hpp"
#include "io/scenario_loader.hpp"
#include "io/scenario_writer.hpp"
#include "math/rotations.hpp"
#include "model/plant.hpp"
#include "model/wind.hpp"

namespace quadtrack {
namespace {

// In-place iterative radix-2 FFT (test helper for the spectrum check).
void fft(std::vector<std::complex<double>>& a) {
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const std::complex<double> w = std::polar(1.0, -2 * std::numbers::pi / static_cast<double>(len));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> wk = 1;
      for (std::size_t k = 0; k < len / 2; ++k, wk *= w) {
        const std::complex<double> u = a[i + k], v = a[i + k + len / 2] * wk;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
      }
    }
  }
}

// Welch estimate (Hann window, 50 % overlap) of the one-sided PSD in (units)²/(rad/s).
std::vector<double> welch(const std::vector<double>& x, double dt, std::size_t seg) {
  std::vector<double> win(seg), psd(seg / 2 + 1, 0.0);
  double wss = 0;
  for (std::size_t i = 0; i < seg; ++i) {
    win[i] = 0.5 * (1 - std::cos(2 * std::numbers::pi * i / seg));
    wss += win[i] * win[i];
  }
  int count = 0;
  for (std::size_t start = 0; start + seg <= x.size(); start += seg / 2, ++count) {
    std::vector<std::complex<double>> a(seg);
    for (std::size_t i = 0; i < seg; ++i) a[i] = x[start + i] * win[i];
    fft(a);
    for (std::size_t k = 0; k <= seg / 2; ++k) psd[k] += std::norm(a[k]);
  }
  // One-sided per rad/s: 2·|X|²·dt/(Σw²) per Hz, divided by 2π.
  for (double& p : psd) p *= 2.0 * dt / (wss * count) / (2 * std::numbers::pi);
  return psd;
}

TEST(Dryden, SpectraMatchTheAnalyticFormsWithinOneDecibelOverTwoDecades) {
  const DrydenScales s = dryden_scales(10.0, 8.0);
  const double V = 20.0, dt = 0.01;
  const std::size_t seg = 1 << 16;
  for (int c : {0, 2}) {  // u (first-order form) and w (second-order form; v has the same form)
    const double T = (c == 0 ? s.L_u_m : s.L_w_m) / V;
    const std::vector<double> x = dryden_component(s, V, c, dt, seg * 64, 11 + c);
    const std::vector<double> psd = welch(x, dt, seg);
    const double dw = 2 * std::numbers::pi / (seg * dt);
    double worst_db = 0;
    for (int k = 0; k <= 20; ++k) {
      const double w = (0.1 / T) * std::pow(100.0, k / 20.0);  // two decades, centred on the corner 1/T
      // Average the bins within ±12 % of w (a smoothed estimate; the analytic PSD is smooth there).
      double sum = 0, ref = 0;
      int n = 0;
      for (std::size_t b = 1; b < psd.size(); ++b) {
        const double wb = b * dw;
        if (wb < w / 1.12 || wb > w * 1.12) continue;
        sum += psd[b];
        ref += dryden_psd(s, V, c, wb);
        ++n;
      }
      ASSERT_GT(n, 0);
      worst_db = std::max(worst_db, std::abs(10 * std::log10(sum / ref)));
    }
    EXPECT_LT(worst_db, 1.0) << "component " << c;
  }
}

TEST(Dryden, VarianceAndSeedReproducibility) {
  const DrydenScales s = dryden_scales(10.0, 8.0);
  const std::vector<double> a = dryden_component(s, 20.0, 1, 0.01, 200000, 5);
  EXPECT_EQ(a, dryden_component(s, 20.0, 1, 0.01, 200000, 5));  // same seed: the same series, bit for bit
  EXPECT_NE(a, dryden_component(s, 20.0, 1, 0.01, 200000, 6));
  double var = 0;
  for (double v : a) var += v * v;
  var /= a.size();
  // 2000 s is ~300 correlation times of the v form: the sample variance is within ~15 % of σ_v².
  EXPECT_NEAR(std::sqrt(var), s.sigma_v_mps, 0.15 * s.sigma_v_mps);
  // The low-altitude scales: L_w = h, σ_w = 0.1 W20.
  EXPECT_NEAR(s.L_w_m, 10.0, 1e-12);
  EXPECT_NEAR(s.sigma_w_mps, 0.8, 1e-12);
}

TEST(Disturbance, OneMinusCosineGustShape) {
  const std::vector<Disturbance> d = {{DisturbanceType::one_minus_cosine, 2.0, 4.0, Vector3d(3, 0, 0), Vector3d::Zero()}};
  EXPECT_DOUBLE_EQ(disturbance_at(d, 1.9)[0], 0.0);
  EXPECT_NEAR(disturbance_at(d, 4.0)[0], 3.0, 1e-12);  // the peak at mid-gust
  EXPECT_NEAR(disturbance_at(d, 3.0)[0], 1.5, 1e-12);
  EXPECT_DOUBLE_EQ(disturbance_at(d, 6.1)[0], 0.0);
}

TEST(Drag, LinearDragOpposesVelocityRelativeToTheWind) {
  PlantParams p = PlantParams::from_nominal(VehicleParams{}, 1, 1, Vector3d::Zero(), {});
  p.linear_drag_nspm = Vector3d(0.3, 0.3, 0.1);
  const QuadrotorPlant plant(p);
  VehicleState s;
  s.velocity_mps = Vector3d(2, 0, 0);
  const PlantVector x = QuadrotorPlant::from_state(s, Vector4d::Zero());
  ActuatorCommand u;
  u.thrust_n = 0.74 * 9.81;
  EXPECT_NEAR(plant.derivative(x, u, Vector6d::Zero())[3], -0.3 * 2 / 0.74, 1e-12);
  EXPECT_NEAR(plant.derivative(x, u, Vector6d::Zero(), Vector3d(2, 0, 0))[3], 0.0, 1e-12);  // moving with the wind
}

TEST(Sensors, DelayAndNoiseReachTheControllerNotTheRecord) {
  const std::string dir = QUADTRACK_SOURCE_DIR "/scenarios/";
  const RunOutput clean = run_scenario(load_scenario(dir + "paper_helix.yaml", {"duration_s=3"}));
  const RunOutput late = run_scenario(load_scenario(dir + "paper_helix.yaml", {"duration_s=3", "sensors.delay_s=0.02"}));
  const RunOutput noisy = run_scenario(load_scenario(dir + "paper_helix.yaml", {"duration_s=3", "sensors.euler_noise_rad=0.002"}));
  const RunOutput again = run_scenario(load_scenario(dir + "paper_helix.yaml", {"duration_s=3", "sensors.euler_noise_rad=0.002"}));
  ASSERT_EQ(late.sim.status.code, ExitCode::ok);
  // The first 20 ms the controller sees the initial state in both: the same commands.
  EXPECT_EQ(clean.sim.record[0].command, late.sim.record[0].command);
  EXPECT_NE(clean.sim.record[100].command, late.sim.record[100].command);
  // The record holds the true state: its first sample is the initial state exactly, noise or not.
  EXPECT_EQ(noisy.sim.record[0].state.euler_rad, clean.sim.record[0].state.euler_rad);
  EXPECT_NE(noisy.sim.record[500].command, clean.sim.record[500].command);
  EXPECT_EQ(noisy.sim.record.back().state.position_m, again.sim.record.back().state.position_m);  // seeded
}

}  // namespace
}  // namespace quadtrack

namespace quadtrack {
namespace {

// The series is generated as the run goes (two samples and the filters, whatever the duration), and it
// is the series drawn in full before the run, bit for bit: every filter advances every step, each gust
// masked to its window, the sum interpolated linearly. Asking for an earlier time replays the same series.
TEST(Dryden, TheStreamedSeriesIsTheFullSeriesBitForBit) {
  std::vector<Disturbance> ds(2);
  ds[0].type = ds[1].type = DisturbanceType::dryden;
  ds[0].altitude_m = 3, ds[0].wind_speed_20ft_mps = 7.5, ds[0].airspeed_mps = 3, ds[0].seed = 1;
  ds[1].altitude_m = 10, ds[1].wind_speed_20ft_mps = 4, ds[1].airspeed_mps = 5, ds[1].seed = 8;
  ds[1].t_s = 0.5, ds[1].duration_s = 1.0;
  const double dt = 0.001, duration = 3.0;
  const std::size_t n = static_cast<std::size_t>(std::ceil(duration / dt)) + 2;
  std::vector<Eigen::Vector3d> full(n, Eigen::Vector3d::Zero());
  for (const Disturbance& d : ds)
    for (int c = 0; c < 3; ++c) {
      const std::vector<double> v = dryden_component(dryden_scales(d.altitude_m, d.wind_speed_20ft_mps), d.airspeed_mps, c,
                                                     dt, n, d.seed * 3 + c);
      for (std::size_t k = 0; k < n; ++k) {
        const double t = k * dt;
        if (!(t < d.t_s || (d.duration_s > 0 && t > d.t_s + d.duration_s))) full[k][c] += v[k];
      }
    }
  auto expected = [&](double t) -> Eigen::Vector3d {
    const double s = t / dt;
    const std::size_t k = static_cast<std::size_t>(s);
    if (k + 1 >= n) return full.back();
    const double f = s - static_cast<double>(k);
    return (1 - f) * full[k] + f * full[k + 1];
  };
  WindSeries wind(ds, dt, duration);
  for (int pass = 0; pass < 2; ++pass) {  // the second pass starts over at t = 0: a replay
    for (long k = 0; k * dt <= duration + 0.01; ++k) {
      // As RK4 asks: t, t + dt/2 twice, t + dt (which can round above the next step's t = (k + 1)·dt).
      for (double tau : {k * dt, k * dt + dt / 2, k * dt + dt / 2, k * dt + dt}) {
        const Eigen::Vector3d got = wind.at(tau), want = expected(tau);
        ASSERT_EQ(got, want) << "t = " << tau;  // bit for bit
      }
    }
  }
  EXPECT_LE(sizeof(WindSeries), 256u) << "no per-sample storage in the object";
}

// ---- wind.steady_mps: a steady wind under the gusts, acting on the drag through the airspeed ξ̇ − wind.

std::string load_error(const std::string& text, const std::vector<std::string>& sets = {}) {
  try {
    load_scenario_text(text, "w.yaml", sets);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

const std::string kWindy = "name: w\nduration_s: 1\nvehicle: {preset: hummingbird, aero: {enabled: true}}\nreference: {type: hover}\n";

TEST(SteadyWind, IsTheGustSeriesPlusTheConstantBitForBit) {
  // GIVEN two Dryden gusts, one of them switched on late, and a steady wind WHEN sampled as RK4 asks
  // THEN each sample is the gust series' own plus the constant: the same additions in the same order, so
  // exact; and without gusts the series is the constant at every time (a gust model returning it).
  std::vector<Disturbance> ds(2);
  ds[0].type = ds[1].type = DisturbanceType::dryden;
  ds[1].seed = 5, ds[1].t_s = 0.3;
  const Eigen::Vector3d steady(2.0, -1.0, 0.25);
  const double dt = 0.001, duration = 1.0;
  WindSeries gusts(ds, dt, duration), total(ds, dt, duration, steady), alone({}, dt, duration, steady);
  for (long k = 0; k * dt <= duration; ++k)
    for (double tau : {k * dt, k * dt + dt / 2, k * dt + dt}) {
      const Eigen::Vector3d g = gusts.at(tau);
      ASSERT_EQ(total.at(tau), Eigen::Vector3d(steady + g)) << "t = " << tau;
      ASSERT_EQ(total.gust_at(tau), g) << "t = " << tau;
      ASSERT_EQ(alone.at(tau), steady) << "t = " << tau;
    }
  EXPECT_TRUE(alone.empty());  // no gust sources: the steady part needs no filter
}

TEST(SteadyWind, TheDragSeesOnlyTheAirspeedSoAWindIsTheVehicleMovingAgainstIt) {
  // RotorPy's drag acts on the body airspeed Rᵀ(v − w). GIVEN random states, winds and rotor speeds on the
  // hummingbird with every aerodynamic term and a linear drag WHEN the wind w is replaced by the
  // vehicle's velocity shifted by −w THEN every acceleration (linear and angular) is the same: the
  // model depends on v − w only. The only difference is rounding of v − w (1e-15 m/s of 5 m/s) times
  // drag coefficients, far below 1e-9 of the 10 m/s² accelerations.
  Scenario s = load_scenario_text(kWindy, "w.yaml", {"plant.linear_drag_nspm=[0.1, 0.2, 0.3]"});
  const QuadrotorPlant plant(s.plant_params());
  std::mt19937 gen(11);
  std::uniform_real_distribution<double> u(-5, 5), a(-1.2, 1.2);
  for (int trial = 0; trial < 100; ++trial) {
    PlantVector x = PlantVector::Zero();
    const Eigen::Quaterniond q = quaternion_from_euler(Vector3d(a(gen), a(gen), 2 * a(gen)));
    x.segment<4>(6) << q.w(), q.x(), q.y(), q.z();
    x.segment<3>(3) = Vector3d(u(gen), u(gen), u(gen));
    x.segment<3>(10) = Vector3d(u(gen), u(gen), u(gen));
    x.segment<4>(13).setConstant(450.0 + 20 * u(gen));
    const Vector3d wind(u(gen), u(gen), u(gen));
    ActuatorCommand cmd;
    cmd.rotor_thrust_cmd_n.setConstant(1.2);
    PlantVector shifted = x;
    shifted.segment<3>(3) -= wind;
    const PlantVector with_wind = plant.derivative(x, cmd, Vector6d::Zero(), wind);
    const PlantVector still_air = plant.derivative(shifted, cmd, Vector6d::Zero(), Vector3d::Zero());
    EXPECT_LT((with_wind.segment<3>(3) - still_air.segment<3>(3)).norm(), 1e-9) << trial;
    EXPECT_LT((with_wind.segment<3>(10) - still_air.segment<3>(10)).norm(), 1e-9) << trial;
    // ... and the wind does change them (else the equality above would say nothing).
    EXPECT_GT((with_wind.segment<3>(3) - plant.derivative(x, cmd, Vector6d::Zero(), Vector3d::Zero()).segment<3>(3)).norm(), 1e-3);
  }
}

/// The closed loop's last state as the plant's vector (position, velocity, attitude, body rates, rotors).
PlantVector last_plant_state(const QuadrotorPlant& plant, const Sample& last) {
  PlantVector x = QuadrotorPlant::from_state(last.state, Vector4d::Zero());
  plant.set_rotor_thrust(x, last.rotor_thrust_n);
  return x;
}

TEST(SteadyWind, AHoveringVehicleLeansIntoItAsFarAsTheModelsDragAsks) {
  // GIVEN the hummingbird with RotorPy's aerodynamics holding a hover under a steady 2 m/s wind along +x
  // (geometric SE(3) control with integral action) WHEN it has settled THEN it is at rest and its thrust
  // balances weight plus the drag the plant computes for air moving at w past a vehicle at rest: the
  // body z axis lies along m g e3 − R F_aero. At rest the residual acceleration is below 1e-4 m/s², so
  // the thrust direction may differ from the balance by at most m·1e-4/|T| ≈ 1e-5 rad; 1e-4 rad allows
  // for the motor lag's last ripple. The lean is into the wind (thrust tilted towards −x) and well
  // above that tolerance (the rotor drag 4 k_d ω |w| ≈ 0.45 N against 4.9 N of weight: ≈ 5°).
  const std::string hover =
      "name: w\nduration_s: 15\nvehicle: {preset: hummingbird, aero: {enabled: true}}\n"
      "initial_state: {position_m: [0, 0, 1]}\nreference: {type: hover, position_m: [0, 0, 1]}\n"
      "controller: {type: geometric_se3}\n";
  const Scenario windy = load_scenario_text(hover + "wind: {steady_mps: [2, 0, 0]}\n", "w.yaml");
  const RunOutput r = run_scenario(windy, Record::none);
  ASSERT_EQ(r.sim.status.code, ExitCode::ok) << r.sim.status.reason;
  const QuadrotorPlant plant(windy.plant_params());
  const PlantVector x = last_plant_state(plant, r.sim.last);
  ASSERT_LT(x.segment<3>(3).norm(), 1e-4) << "not at rest";
  ActuatorCommand held;  // the motor states act (a lag > 0): the command does not enter the forces
  const PlantVector dx = plant.derivative(x, held, Vector6d::Zero(), windy.steady_wind_mps);
  EXPECT_LT(dx.segment<3>(3).norm(), 1e-4);
  Vector3d force, moment;
  plant.aero_wrench(x, held, windy.steady_wind_mps, force, moment);
  const Matrix3d R = QuadrotorPlant::attitude(x).toRotationMatrix();
  const PlantParams p = windy.plant_params();
  const Vector3d needed = p.mass_kg * p.gravity_mps2 * Vector3d::UnitZ() - R * force;
  const Vector3d body_z = R.col(2);
  const double miss = std::acos(std::clamp(body_z.dot(needed.normalized()), -1.0, 1.0));
  EXPECT_LT(miss, 1e-4);
  const double lean = std::acos(body_z.z());
  RecordProperty("miss_rad", std::to_string(miss));
  RecordProperty("lean_rad", std::to_string(lean));
  RecordProperty("residual_accel_mps2", std::to_string(dx.segment<3>(3).norm()));
  EXPECT_GT(lean, 0.05);
  EXPECT_LT(body_z.x(), -0.04);  // into the wind
  EXPECT_NEAR(body_z.y(), 0.0, 1e-4);
  // Just outside: the same hover in still air does not lean (nothing to balance but weight).
  const RunOutput calm = run_scenario(load_scenario_text(hover, "w.yaml"), Record::none);
  ASSERT_EQ(calm.sim.status.code, ExitCode::ok);
  EXPECT_LT(std::acos(std::clamp(QuadrotorPlant::attitude(last_plant_state(plant, calm.sim.last)).toRotationMatrix()(2, 2), -1.0, 1.0)), 1e-6);
}

TEST(SteadyWind, WithNoDragToActOnItIsRefusedNamingTheKeyAndWhy) {
  // Aerodynamics off and no linear drag: the wind would change nothing, so it is an error naming it.
  const std::string base = "name: w\nduration_s: 1\nreference: {type: hover}\n";
  const std::string e = load_error(base + "wind: {steady_mps: [1, 0, 0]}\n");
  EXPECT_NE(e.find("w.yaml:4"), std::string::npos) << e;
  EXPECT_NE(e.find("wind.steady_mps: got [1, 0, 0]"), std::string::npos) << e;
  EXPECT_NE(e.find("acts only through drag"), std::string::npos) << e;
  EXPECT_NE(e.find("vehicle.aero.enabled is false"), std::string::npos) << e;
  // Aerodynamics on with every coefficient zero is no drag either.
  EXPECT_NE(load_error(base + "vehicle: {aero: {enabled: true}}\nwind: {steady_mps: [1, 0, 0]}\n").find("every coefficient 0"),
            std::string::npos);
  // Just inside each edge: a zero wind (the default, harmless), a linear drag, aerodynamics with a coefficient.
  EXPECT_EQ(load_error(base + "wind: {steady_mps: [0, 0, 0]}\n"), "");
  EXPECT_EQ(load_error(base + "plant: {linear_drag_nspm: [0.01, 0, 0]}\nwind: {steady_mps: [1, 0, 0]}\n"), "");
  EXPECT_EQ(load_error(kWindy + "wind: {steady_mps: [1, 0, 0]}\n"), "");
  // The range: |w| at most 1e4 m/s per axis, NaN never.
  EXPECT_NE(load_error(kWindy + "wind: {steady_mps: [1e5, 0, 0]}\n").find("wind.steady_mps"), std::string::npos);
  EXPECT_NE(load_error(kWindy + "wind: {steady_mps: [.nan, 0, 0]}\n").find("wind.steady_mps"), std::string::npos);
}

TEST(SteadyWind, ALinearDragOnlyAlongAxesTheWindDoesNotBlowAlongIsRefusedAndTheBodyFramesAeroIsNot) {
  // The rule is exact: plant.linear_drag_nspm acts along the inertial axes, D ⊙ (wind − ξ̇), so a wind
  // along x with drag along z only changes no derivative at any state (checked below bit for bit) and is
  // refused; a wind with a component along the drag's axis is taken. vehicle.aero acts in the body frame
  // on Rᵀ(ξ̇ − wind): a drag coefficient along body z alone is reached by a wind along x at a tilt, so it
  // is taken (and the derivative differs there).
  const std::string base = "name: w\nduration_s: 1\nreference: {type: hover}\n";
  const std::string z_drag = base + "plant: {linear_drag_nspm: [0, 0, 0.01]}\n";
  const std::string e = load_error(z_drag + "wind: {steady_mps: [1, 0, 0]}\n");
  EXPECT_NE(e.find("w.yaml:5"), std::string::npos) << e;
  EXPECT_NE(e.find("wind.steady_mps: got [1, 0, 0]"), std::string::npos) << e;
  EXPECT_NE(e.find("plant.linear_drag_nspm [0, 0, 0.01]"), std::string::npos) << e;
  EXPECT_NE(load_error(z_drag, {"wind.steady_mps=[1, -2, 0]"}).find("none of which the wind blows along"), std::string::npos);
  // Just inside: the smallest component along z.
  EXPECT_EQ(load_error(z_drag + "wind: {steady_mps: [1, 0, 1e-300]}\n"), "");
  // Why: at a tilted, moving state the x wind leaves the z-only linear drag's derivative unchanged ...
  PlantVector x = PlantVector::Zero();
  x.segment<3>(3) = Vector3d(0.7, -0.4, 0.3);
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.5, Vector3d(1, 2, 0).normalized()));
  x[6] = tilt.w(), x[7] = tilt.x(), x[8] = tilt.y(), x[9] = tilt.z();
  const ActuatorCommand u;
  const QuadrotorPlant linear(load_scenario_text(z_drag, "w.yaml").plant_params());
  EXPECT_EQ(linear.derivative(x, u, Vector6d::Zero(), Vector3d(1, 0, 0)), linear.derivative(x, u, Vector6d::Zero(), Vector3d::Zero()));
  // ... while body-frame aerodynamics with c_D along body z only are reached by it: taken, and it acts.
  const std::string aero_z = base + "vehicle: {aero: {enabled: true, parasitic_drag_n_s2_per_m2: [0, 0, 0.01]}}\n";
  EXPECT_EQ(load_error(aero_z + "wind: {steady_mps: [1, 0, 0]}\n"), "");
  const QuadrotorPlant aero(load_scenario_text(aero_z, "w.yaml").plant_params());
  EXPECT_GT((aero.derivative(x, u, Vector6d::Zero(), Vector3d(1, 0, 0)) - aero.derivative(x, u, Vector6d::Zero(), Vector3d::Zero()))
                .segment<3>(3)
                .norm(),
            1e-4);
}

TEST(SteadyWind, RoundTripsThroughScenarioYamlAndSet) {
  const Scenario set = load_scenario_text(kWindy, "w.yaml", {"wind.steady_mps=[1.5, -0.5, 0.25]"});
  EXPECT_EQ(set.steady_wind_mps, Vector3d(1.5, -0.5, 0.25));
  EXPECT_EQ(set.sim_config().steady_wind_mps, set.steady_wind_mps);
  const std::string yaml = scenario_to_yaml(set);
  const Scenario again = load_scenario_text(yaml, "scenario.yaml");
  EXPECT_EQ(again.steady_wind_mps, set.steady_wind_mps);
  EXPECT_EQ(scenario_to_yaml(again), yaml);
  // At its default, scenario.yaml has no wind section (what scenarios wrote before the key existed).
  EXPECT_EQ(scenario_to_yaml(load_scenario_text(kWindy, "w.yaml")).find("wind:"), std::string::npos);
  // A --set turning the aerodynamics off under a file's wind is refused as the file would be.
  EXPECT_NE(load_error(kWindy + "wind: {steady_mps: [1, 0, 0]}\n", {"vehicle.aero.enabled=false"}).find("wind.steady_mps"),
            std::string::npos);
}

}  // namespace
}  // namespace quadtrack
