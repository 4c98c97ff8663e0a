#include "model/presets.hpp"

#include <cmath>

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
    p.source = "RotorPy crazyflie_params.py (Förster 2015; Bitcraze thrust/rpm measurements)";
    p.vehicle.mass_kg = 0.03;
    p.vehicle.arm_length_m = 0.043;
    p.vehicle.inertia_kgm2 = Vector3d(1.43e-5, 1.43e-5, 2.89e-5);
    p.actuator = speed_model_rotors(2.3e-8, 7.8e-10, 0.0, 2500.0, 0.072);
    out.push_back(p);
  }
  {
    // A 450-class quadrotor: PX4's SIH (simulation-in-hardware) default quad-x, as transcribed by
    // RotorPy (rotorpy/vehicles/px4_params/sihsim_quadx.py): 1 kg, J = diag(0.025, 0.025, 0.030),
    // rotors at (±0.17, ±0.17) m (arm 0.17·√2), 5 N and 0.1 N·m per rotor at 1000 rad/s, τ_m = 50 ms.
    VehiclePreset p;
    p.name = "quad450";
    p.source = "PX4 SIH quad-x defaults (SIH_MASS, SIH_IXX.., SIH_T_MAX, SIH_Q_MAX, SIH_T_TAU) via RotorPy sihsim_quadx.py";
    p.vehicle.mass_kg = 1.0;
    p.vehicle.arm_length_m = 0.17 * std::sqrt(2.0);
    p.vehicle.inertia_kgm2 = Vector3d(0.025, 0.025, 0.030);
    p.actuator = speed_model_rotors(5e-6, 1e-7, 0.0, 1000.0, 0.05);
    out.push_back(p);
  }
  {
    // RotorPy's "hummingbird" (AscTec Hummingbird; rotorpy/vehicles/hummingbird_params.py): 0.5 kg,
    // J = diag(3.65e-3, 3.68e-3, 7.03e-3), arm 0.17 m, k_F = 5.57e-6, k_M = 1.36e-7, ω ≤ 1500 rad/s
    // (12.5 N per rotor), τ_m = 5 ms — for cross-checking against that simulator.
    VehiclePreset p;
    p.name = "hummingbird";
    p.source = "RotorPy hummingbird_params.py (AscTec Hummingbird)";
    p.vehicle.mass_kg = 0.5;
    p.vehicle.arm_length_m = 0.17;
    p.vehicle.inertia_kgm2 = Vector3d(3.65e-3, 3.68e-3, 7.03e-3);
    p.actuator = speed_model_rotors(5.57e-6, 1.36e-7, 0.0, 1500.0, 0.005);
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
