# Hover at 1 m on four rotors (plus layout, motor lag, rotor thrust limits) with small sustained steps on
# all six degrees of freedom, sized to the rotors' authority (yaw authority is c·ΣT ≈ 0.16 N m here).
# Nominal plant with cross inertia terms. Not a paper experiment: a realistic-actuator check.
name: hover_rotors
duration_s: 30
vehicle: {mass_kg: 0.74, arm_length_m: 0.21, gravity_mps2: 9.81, inertia_kgm2: [0.004, 0.004, 0.0084],
          inertia_check: positive_definite}   # Table 1: Izz = 0.0084 > Ixx + Iyy = 0.008, no rigid body's
plant:
  mass_scale: 1.0
  inertia_scale: 1.0
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
  actuator:
    mode: rotors
    layout: plus
    rotor_thrust_max_n: 5.0
    motor_time_constant_s: 0.02
    drag_to_thrust_m: 0.016
initial_state: {position_m: [0, 0, 1], euler_rad: [0, 0, 0]}
reference: {type: hover, position_m: [0, 0, 1], yaw_rad: 0}
controller:
  type: underactuated_hinf
  inner: {omega1: 0.1, omega2: 3, omega3: 9, omega_u: 1.5, gamma: 3, rate_hz: 1000}
  outer: {dt_s: 0.1, horizon_N2: 6, control_horizon_Nu: 3, Q_diag: [5, 5, 10, 5, 5, 10], R_diag: [65, 65]}
disturbances:
  - {type: step, t_s: 2,  force_n: [0.3, 0, 0]}
  - {type: step, t_s: 6,  force_n: [0, -0.3, 0]}
  - {type: step, t_s: 10, force_n: [0, 0, -0.5]}
  - {type: step, t_s: 14, moment_nm: [0.05, 0, 0]}
  - {type: step, t_s: 18, moment_nm: [0, 0.05, 0]}
  - {type: step, t_s: 22, moment_nm: [0, 0, 0.03]}
simulation: {dt_s: 0.001, log_rate_hz: 100}
