# A fast circle on which the tilt limit binds (docs/CONSTRAINED_MPC.md): 1 m radius at 1.5 rad/s
# (2.25 m/s² of centripetal acceleration, a 13° tilt in steady flight) from 1 m off the circle's start, with
# the paper's +40 % plant, a 0.45 rad (26°) tilt limit and four disturbance steps. Fly it both ways:
#   quadtrack run scenarios/aggressive_circle.yaml                                         (clamp)
#   quadtrack run scenarios/aggressive_circle.yaml --set controller.outer.tilt_handling=constrained
# or scripts/constrained_mpc.sh for the page.
name: aggressive_circle
description: "Circle of 1 m at 1.5 rad/s, z = 2 m, tilt limit 0.45 rad; MPCxy + underactuated NL Hinf"
duration_s: 20

vehicle: {mass_kg: 0.74, arm_length_m: 0.21, gravity_mps2: 9.81, inertia_kgm2: [0.004, 0.004, 0.0084],
          inertia_check: positive_definite}   # Table 1: Izz = 0.0084 > Ixx + Iyy = 0.008, no rigid body's

plant:
  mass_scale: 1.4
  inertia_scale: 1.4
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
  actuator: {mode: wrench, thrust_min_n: 0, thrust_max_n: 20, torque_max_nm: [2, 2, 2]}

initial_state:
  position_m: [0, 0, 2]
  euler_rad: [0, 0, 0]

reference:
  type: circle3d
  center_m: [0, 0]
  radius_m: 1.0
  angular_rate_radps: 1.5
  z0_m: 2.0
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
    max_tilt_rad: 0.45
    tilt_handling: clamp
    prefilter_bandwidth_radps: 10

disturbances:
  - {type: step, t_s: 5,  moment_nm: [0, 0, 1]}
  - {type: step, t_s: 10, force_n: [0, 0, -1]}
  - {type: step, t_s: 12, force_n: [1, 0, 0]}
  - {type: step, t_s: 15, force_n: [0, 1, 0]}

simulation: {dt_s: 0.001, log_rate_hz: 100, max_position_error_m: 10}
# The run ends 5 s after its last step: judge settling 3 s after it (the final window is then its last
# 2 s), so that a chase orbit at the tilt limit is told from a run that settled instead of reporting
# settling not observed (docs/CONSTRAINED_MPC.md).
metrics: {settle_after_disturbance_s: 3}
