# The paper's circle (proposed controller, disturbances as in the paper) over the whole ±40 % box of
# mass and principal inertias: `quadtrack sweep scenarios/circle_uncertainty.yaml` (1,000 LHS samples).
name: circle_uncertainty
description: "Circle x=0.5cos(pi t/20), y=0.5sin(pi t/20), z=3-2cos(pi t/20), psi=pi/3; MPCxy + underactuated NL Hinf"
duration_s: 40                 # one period of the circle

vehicle: {mass_kg: 0.74, arm_length_m: 0.21, gravity_mps2: 9.81, inertia_kgm2: [0.004, 0.004, 0.0084],
          inertia_check: positive_definite}   # Table 1: Izz = 0.0084 > Ixx + Iyy = 0.008, no rigid body's

plant:
  mass_scale: 1.0              # the sampled factors multiply these
  inertia_scale: 1.0
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}   # reconstruction, as for the helix
  actuator: {mode: wrench, thrust_min_n: 0, thrust_max_n: 20, torque_max_nm: [2, 2, 2]}

initial_state:
  position_m: [0, 0.2, 0.5]
  euler_rad: [0, 0, 0.5]

reference:
  type: circle3d
  center_m: [0, 0]
  radius_m: 0.5
  angular_rate_radps: 0.15707963267948966   # pi/20
  z0_m: 3.0
  z_amplitude_m: 2.0
  yaw_rad: 1.0471975511965976               # pi/3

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
    max_tilt_rad: 0.6
    prefilter_bandwidth_radps: 10

# "as before" (reconstruction): the helix schedule.
disturbances:
  - {type: step, t_s: 5,  moment_nm: [0, 0, 1]}
  - {type: step, t_s: 10, force_n: [0, 0, -1]}
  - {type: step, t_s: 15, moment_nm: [1, 0, 0]}
  - {type: step, t_s: 20, force_n: [1, 0, 0]}
  - {type: step, t_s: 25, moment_nm: [0, 1, 0]}
  - {type: step, t_s: 30, force_n: [0, 1, 0]}

simulation: {dt_s: 0.001, log_rate_hz: 100, max_position_error_m: 10}

uncertainty:
  parameters: {mass: [0.6, 1.4], Ixx: [0.6, 1.4], Iyy: [0.6, 1.4], Izz: [0.6, 1.4]}
  sampling: lhs
  samples: 1000
  seed: 1
