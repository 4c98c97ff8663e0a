# The paper's helix under realistic conditions: Dryden turbulence acting through a linear drag, sensor
# noise and delay, and a Monte Carlo over the ±40 % box (`quadtrack sweep scenarios/helix_turbulence.yaml`).
name: helix_turbulence
description: "The paper's helix in Dryden turbulence, with sensor noise and a 5 ms measurement delay"
duration_s: 40                 # reconstruction: the paper does not state the length

vehicle:                       # nominal model, paper Table 1 (what the controllers know)
  mass_kg: 0.74
  arm_length_m: 0.21
  gravity_mps2: 9.81
  inertia_kgm2: [0.004, 0.004, 0.0084]
  inertia_check: positive_definite   # Table 1: Izz = 0.0084 > Ixx + Iyy = 0.008, no rigid body's (docs/RESULTS.md)

plant:                         # the simulated "more accurate model"
  mass_scale: 1.0              # the campaign samples mass and inertia (uncertainty, below)
  inertia_scale: 1.0
  linear_drag_nspm: [0.25, 0.25, 0.15]   # lumped rotor/body drag, a typical order for a 0.7 kg vehicle
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}   # reconstruction: 1.5-2.5 % of Ixx
  actuator:
    mode: wrench               # paper mode: U1 and the generalised torques saturated directly
    thrust_min_n: 0
    thrust_max_n: 20           # reconstruction: about 2.75 x nominal weight
    torque_max_nm: [2, 2, 2]   # reconstruction: above the paper's 1 N m disturbances

initial_state:
  position_m: [0, 0, 0.5]
  euler_rad: [0, 0, 0.5]
  velocity_mps: [0, 0, 0]      # reconstruction
  euler_rate_radps: [0, 0, 0]  # reconstruction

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
  inner:
    omega1: 0.1
    omega2: 3
    omega3: 9
    omega_u: 1.5
    gamma: 3.0                 # reconstruction: not given; the gains do not depend on it
    rate_hz: 1000
  outer:
    dt_s: 0.1                  # reconstruction (IMPLEMENTATION_NOTES section 4)
    horizon_N2: 6
    control_horizon_Nu: 3
    Q_diag: [5, 5, 10, 5, 5, 10]
    R_diag: [65, 65]
    terminal: dare             # reconstruction (IMPLEMENTATION_NOTES section 4)
    max_tilt_rad: 0.6
    prefilter_bandwidth_radps: 10   # reconstruction

# Continuous turbulence (moderate: W20 = 7.5 m/s) for the whole run, plus the paper's 6-DOF steps.
disturbances:
  - {type: dryden, t_s: 0, airspeed_mps: 3, altitude_m: 3, wind_speed_20ft_mps: 7.5, seed: 1}
  - {type: step, t_s: 5,  moment_nm: [0, 0, 1]}
  - {type: step, t_s: 10, force_n: [0, 0, -1]}
  - {type: step, t_s: 15, moment_nm: [1, 0, 0]}
  - {type: step, t_s: 20, force_n: [1, 0, 0]}
  - {type: step, t_s: 25, moment_nm: [0, 1, 0]}
  - {type: step, t_s: 30, force_n: [0, 1, 0]}

# What the controllers see: the state 5 ms late, with Gaussian noise of a good GNSS-RTK/motion-capture and
# IMU-grade attitude estimate.
sensors: {position_noise_m: 0.005, velocity_noise_mps: 0.02, euler_noise_rad: 0.002, euler_rate_noise_radps: 0.01, delay_s: 0.005, seed: 1}

# Each sample flies its own turbulence and noise realisation and a plant within ±40 %.
uncertainty:
  parameters: {mass: [0.6, 1.4], Ixx: [0.6, 1.4], Iyy: [0.6, 1.4], Izz: [0.6, 1.4]}
  sampling: monte_carlo
  samples: 200
  seed: 3

simulation:
  dt_s: 0.001
  log_rate_hz: 100
  max_position_error_m: 10
