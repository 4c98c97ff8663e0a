#include "model/presets.hpp"

#include <array>
#include <cmath>
#include <string>

namespace quadtrack {

namespace {

ActuatorParams speed_model_rotors(double k_f, double k_m, double w_min, double w_max, double tau_s) {
  ActuatorParams a;
  a.mode = ActuatorMode::rotors;
  a.layout = RotorLayout::x;
  a.thrust_coefficient = k_f;
  a.moment_coefficient = k_m;
  a.rotor_speed_min_radps = w_min;
  a.rotor_speed_max_radps = w_max;
  a.motor_time_constant_s = tau_s;
  a.derive_from_speed_model();
  return a;
}

// A RotorPy `rotor_pos` / `rotor_directions` table: positions d·(x, y, 0), directions as RotorPy's (whose
// sign is ours: +1 is a drag torque on the body along +z_B).
std::array<RotorSpec, 4> rotorpy_table(double d, const std::array<std::array<double, 2>, 4>& xy,
                                       const std::array<int, 4>& directions) {
  std::array<RotorSpec, 4> t;
  for (int i = 0; i < 4; ++i) {
    t[i].position_m = Vector3d(d * xy[i][0], d * xy[i][1], 0.0);
    t[i].direction = directions[i];
  }
  return t;
}

// RotorPy's hummingbird and crazyflie numbering: 1 front-left, 2 front-right, 3 back-right, 4 back-left
// (x forward, y left), unit vectors (±0.70710678118, ±0.70710678118) as RotorPy writes them.
constexpr double kR = 0.70710678118;
const std::array<std::array<double, 2>, 4> kRotorPyQuadX{{{kR, kR}, {kR, -kR}, {-kR, -kR}, {-kR, kR}}};

// The RotorPy snapshot the presets and tests/data/rotorpy/ were taken from.
constexpr const char* kRotorPy = "RotorPy (github.com/spencerfolk/rotorpy, commit 9b760b8, 2026-04-22)";

std::vector<VehiclePreset> make_presets() {
  std::vector<VehiclePreset> out;
  {
    // The paper's vehicle (Raffo, Ortega & Rubio, Table 1) on rotors. The rotors are our reconstruction
    // (the paper flies an idealised wrench actuator): 5 N each (20 N in all, the wrench mode's thrust
    // limit), 20 ms lag, drag-to-thrust 0.016 m — as in scenarios/rotor_*.yaml.
    VehiclePreset p;
    p.name = "paper_rotors";
    p.source = "Raffo, Ortega & Rubio, Table 1 (vehicle); rotors: quadtrack's reconstruction (docs/ROTOR_FLIGHT.md)";
    p.vehicle = VehicleParams{};
    p.actuator.mode = ActuatorMode::rotors;
    p.actuator.layout = RotorLayout::x;
    p.actuator.rotor_thrust_min_n = 0.0;
    p.actuator.rotor_thrust_max_n = 5.0;
    p.actuator.motor_time_constant_s = 0.02;
    p.actuator.drag_to_thrust_m = 0.016;
    out.push_back(p);
  }
  {
    // Crazyflie 2.x, as parameterised by RotorPy (rotorpy/vehicles/crazyflie_params.py, which cites
    // Förster 2015, "System Identification of the Crazyflie 2.0 Nano Quadrocopter", and Bitcraze's
    // thrust and rpm measurements): 30 g, J = diag(1.43e-5, 1.43e-5, 2.89e-5), arm 43 mm,
    // k_F = 2.3e-8, k_M = 7.8e-10, ω ≤ 2500 rad/s, τ_m = 72 ms.
    VehiclePreset p;
    p.name = "crazyflie2";
    p.source = std::string(kRotorPy) + " rotorpy/vehicles/crazyflie_params.py (Förster 2015; Bitcraze thrust/rpm measurements)";
    p.vehicle.mass_kg = 0.03;
    p.vehicle.arm_length_m = 0.043;
    p.vehicle.inertia_kgm2 = Vector3d(1.43e-5, 1.43e-5, 2.89e-5);
    p.actuator = speed_model_rotors(2.3e-8, 7.8e-10, 0.0, 2500.0, 0.072);
    p.actuator.layout = RotorLayout::table;
    p.actuator.rotors = rotorpy_table(0.043, kRotorPyQuadX, {1, -1, 1, -1});
    // RotorPy's aerodynamics for it: no parasitic drag, k_d = 1.02506e-6, k_z = 7.553e-7.
    p.vehicle.aero.rotor_drag = 10.2506e-07;
    p.vehicle.aero.induced_inflow = 7.553e-07;
    out.push_back(p);
  }
  {
    // A 450-class quadrotor: PX4's SIH (simulation-in-hardware) default quad-x, as transcribed by
    // RotorPy (rotorpy/vehicles/px4_params/sihsim_quadx.py): 1 kg, J = diag(0.025, 0.025, 0.030),
    // rotors at (±0.17, ±0.17) m (arm 0.17·√2), 5 N and 0.1 N·m per rotor at 1000 rad/s, τ_m = 50 ms.
    VehiclePreset p;
    p.name = "quad450";
    p.source = "PX4 SIH quad-x defaults (SIH_MASS, SIH_IXX.., SIH_T_MAX, SIH_Q_MAX, SIH_T_TAU) via " + std::string(kRotorPy) +
               " rotorpy/vehicles/px4_sihsim_quadx_params.py";
    p.vehicle.mass_kg = 1.0;
    p.vehicle.arm_length_m = 0.17 * std::sqrt(2.0);
    p.vehicle.inertia_kgm2 = Vector3d(0.025, 0.025, 0.030);
    p.actuator = speed_model_rotors(5e-6, 1e-7, 0.0, 1000.0, 0.05);
    // PX4's quad-x numbering and spin as RotorPy transcribes it: 1 front-right, 2 back-left, 3 front-left,
    // 4 back-right; 1 and 2 counter-clockwise (−1), 3 and 4 clockwise (+1).
    p.actuator.layout = RotorLayout::table;
    p.actuator.rotors = rotorpy_table(0.17, {{{1.0, -1.0}, {-1.0, 1.0}, {1.0, 1.0}, {-1.0, -1.0}}}, {-1, -1, 1, 1});
    p.vehicle.aero.parasitic_drag = Vector3d(1e-2, 1e-2, 1e-2);
    out.push_back(p);
  }
  {
    // RotorPy's "hummingbird" (AscTec Hummingbird; rotorpy/vehicles/hummingbird_params.py): 0.5 kg,
    // J = diag(3.65e-3, 3.68e-3, 7.03e-3), arm 0.17 m, k_F = 5.57e-6, k_M = 1.36e-7, ω ≤ 1500 rad/s
    // (12.5 N per rotor), τ_m = 5 ms — for cross-checking against that simulator.
    VehiclePreset p;
    p.name = "hummingbird";
    p.source = std::string(kRotorPy) + " rotorpy/vehicles/hummingbird_params.py (AscTec Hummingbird)";
    p.vehicle.mass_kg = 0.5;
    p.vehicle.arm_length_m = 0.17;
    p.vehicle.inertia_kgm2 = Vector3d(3.65e-3, 3.68e-3, 7.03e-3);
    p.actuator = speed_model_rotors(5.57e-6, 1.36e-7, 0.0, 1500.0, 0.005);
    p.actuator.layout = RotorLayout::table;
    p.actuator.rotors = rotorpy_table(0.17, kRotorPyQuadX, {1, -1, 1, -1});
    // RotorPy's aerodynamics for it: c_D = (0.005, 0.005, 0.01), k_d = 1.19e-4, k_z = 2.32e-4, k_h = 3.39e-3.
    p.vehicle.aero.parasitic_drag = Vector3d(0.5e-2, 0.5e-2, 1e-2);
    p.vehicle.aero.rotor_drag = 1.19e-04;
    p.vehicle.aero.induced_inflow = 2.32e-04;
    p.vehicle.aero.translational_lift = 3.39e-3;
    out.push_back(p);
  }
  return out;
}

}  // namespace

const std::vector<VehiclePreset>& vehicle_presets() {
  static const std::vector<VehiclePreset> presets = make_presets();
  return presets;
}

const VehiclePreset* find_vehicle_preset(const std::string& name) {
  for (const VehiclePreset& p : vehicle_presets())
    if (p.name == name) return &p;
  return nullptr;
}

}  // namespace quadtrack
