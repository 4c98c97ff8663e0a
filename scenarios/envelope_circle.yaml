# One cell of the flight-envelope map (docs/CONSTRAINED_MPC.md, "Where each mode flies"): a circle of
# radius_m at angular_rate_radps entered from rest at its start point (x = r, y = 0), no disturbance, the
# paper's +40 % plant and inner loop; tools/flight_envelope.py sets radius, rate, tilt limit, tilt handling
# and the controller per cell. Steady flight on it needs a tilt of atan(r ω² / g).
name: envelope_circle
description: "Circle from rest on it, for the flight-envelope map; MPCxy + underactuated NL Hinf"
duration_s: 30

vehicle: {mass_kg: 0.74, arm_length_m: 0.21, gravity_mps2: 9.81, inertia_kgm2: [0.004, 0.004, 0.0084],
          inertia_check: positive_definite}   # Table 1: Izz = 0.0084 > Ixx + Iyy = 0.008, no rigid body's

plant:
  mass_scale: 1.4
  inertia_scale: 1.4
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
  actuator: {mode: wrench, thrust_min_n: 0, thrust_max_n: 20, torque_max_nm: [2, 2, 2]}

initial_state:
  position_m: [1.5, 0, 1]   # the circle's start point (x = r at t = 0); set with the radius
  euler_rad: [0, 0, 0]

reference:
  type: circle3d
  center_m: [0, 0]
  radius_m: 1.5
  angular_rate_radps: 1.2
  z0_m: 1.0
  z_amplitude_m: 0.0
  yaw_rad: 0.0

controller:
  type: underactuated_hinf
  inner: {omega1: 0.1, omega2: 3, omega3: 9, omega_u: 1.5, gamma: 3.0, rate_hz: 1000}
  outer:
    dt_s: 0.1
    horizon_N2: 6
    control_horizon_Nu: 3
    Q_diag: [5, 5, 10, 5, 5, 10]
    R_diag: [65, 65]
    terminal: dare
    max_tilt_rad: 0.3
    tilt_handling: clamp
    prefilter_bandwidth_radps: 10

simulation: {dt_s: 0.001, log_rate_hz: 100, max_position_error_m: 10}
