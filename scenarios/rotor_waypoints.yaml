# The waypoint spline (scenarios/waypoints.yaml) flown on four rotors instead of the paper's idealised wrench actuator: the paper's
# vehicle (Table 1) with +40 % mass and inertia and cross inertia, x layout, 5 N per rotor (20 N in all,
# the wrench mode's thrust limit), 20 ms motor lag. Yaw authority is c·min(U1 − 4·f_min, 4·f_max − U1)
# ≈ 0.016 × 10 = 0.16 N·m at hover, so the paper's 1 N·m steps cannot be resisted; the steps here are
# sized to the rotors' authority (about a third of each channel's margin at hover). Not a paper
# experiment: the rotor-level check of the paper's structures (docs/ROTOR_FLIGHT.md).
name: rotor_waypoints
duration_s: 25
vehicle: {preset: paper_rotors}   # Table 1 vehicle; x layout, 5 N per rotor, 20 ms lag, c = 0.016 m (quadtrack presets)
plant:
  mass_scale: 1.4
  inertia_scale: 1.4
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
initial_state: {position_m: [0, 0, 1], euler_rad: [0, 0, 0]}
reference:
  type: waypoints
  points:
    - {t_s: 0,  position_m: [0, 0, 1]}
    - {t_s: 5,  position_m: [1, 0, 1.5]}
    - {t_s: 10, position_m: [1, 1, 2]}
    - {t_s: 15, position_m: [0, 1, 1.5]}
    - {t_s: 20, position_m: [0, 0, 1]}
  yaw_rad: 0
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
# The run ends 5 s after its last step that acts: judge settling 3 s after it (the final window is then
# its last 2 s), so that docs/ROTOR_FLIGHT.md can tell a case that settled from one that did not instead of
# reporting settling not observed.
metrics: {settle_after_disturbance_s: 3}
