# The paper's helix flown on four rotors instead of the paper's idealised wrench actuator: the paper's
# vehicle (Table 1) with +40 % mass and inertia and cross inertia, x layout, 5 N per rotor (20 N in all,
# the wrench mode's thrust limit), 20 ms motor lag. Yaw authority is c·min(U1 − 4·f_min, 4·f_max − U1)
# ≈ 0.016 × 10 = 0.16 N·m at hover, so the paper's 1 N·m steps cannot be resisted; the steps here are
# sized to the rotors' authority (about a third of each channel's margin at hover). Not a paper
# experiment: the rotor-level check of the paper's structures (docs/ROTOR_FLIGHT.md).
name: rotor_helix
duration_s: 40
vehicle: {preset: paper_rotors}   # Table 1 vehicle; x layout, 5 N per rotor, 20 ms lag, c = 0.016 m (quadtrack presets)
plant:
  mass_scale: 1.4
  inertia_scale: 1.4
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
initial_state: {position_m: [0, 0, 0.5], euler_rad: [0, 0, 0.5]}
reference:
  type: helix
  center_m: [0, 0]
  radius_m: 0.5
  angular_rate_radps: 0.5
  phase_rad: 0
  z0_m: 1.0
  climb_rate_mps: 0.1
  yaw_rad: 1.0471975511965976  # pi/3
controller:
  type: underactuated_hinf
  # No weights: controller.defaults flies the paper's on this vehicle (Table 1's), and the design's on the
  # presets docs/ROTOR_FLIGHT.md puts under it (tools/rotor_cases.py preset_sets, which also sizes the
  # cross inertia and the steps to the preset: this file's are too large for the Crazyflie).
  inner: {rate_hz: 1000}
  outer: {dt_s: 0.1, horizon_N2: 6, control_horizon_Nu: 3, Q_diag: [5, 5, 10, 5, 5, 10], R_diag: [65, 65]}
disturbances:
  - {type: step, t_s: 5,  moment_nm: [0, 0, 0.03]}
  - {type: step, t_s: 10, force_n: [0, 0, -0.5]}
  - {type: step, t_s: 15, moment_nm: [0.05, 0, 0]}
  - {type: step, t_s: 20, force_n: [0.3, 0, 0]}
  - {type: step, t_s: 25, moment_nm: [0, 0.05, 0]}
  - {type: step, t_s: 30, force_n: [0, 0.3, 0]}
simulation: {dt_s: 0.001, log_rate_hz: 100}
