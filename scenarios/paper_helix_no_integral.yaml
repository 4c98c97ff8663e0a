# The paper's first experiment (section 6, Figs 3-7): the vertical helix with sustained disturbances on
# all six degrees of freedom, flown on the "more accurate" plant (cross inertia terms, saturated inputs,
# +40 % mass and inertia). Values marked "reconstruction" are not given by the paper; see
# docs/RESULTS.md and ../shared/paper/IMPLEMENTATION_NOTES.md section 5.
name: paper_helix_no_integral
description: "Helix x=0.5cos(t/2), y=0.5sin(t/2), z=1+t/10, psi=pi/3; MPCxy + underactuated NL Hinf, omega3=0 (the paper's ablation)"
duration_s: 40                 # reconstruction: the paper does not state the length

vehicle:                       # nominal model, paper Table 1 (what the controllers know)
  mass_kg: 0.74
  arm_length_m: 0.21
  gravity_mps2: 9.81
  inertia_kgm2: [0.004, 0.004, 0.0084]
  inertia_check: positive_definite   # Table 1: Izz = 0.0084 > Ixx + Iyy = 0.008, no rigid body's (docs/RESULTS.md)

plant:                         # the simulated "more accurate model"
  mass_scale: 1.4              # reconstruction: +40 % parametric uncertainty, as in the circle experiment
  inertia_scale: 1.4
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
    omega3: 0                  # the paper's ablation: no integral action in the inner loop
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

# Persistent steps of section 6. Moments are about the body axes (p, q, r = roll, pitch, yaw):
# A_r = 1 N m at 5 s; A_z = -1 N at 10 s; A_p = 1 N m at 15 s; A_x = 1 N at 20 s; A_q = 1 N m at 25 s;
# A_y = 1 N at 30 s.
disturbances:
  - {type: step, t_s: 5,  moment_nm: [0, 0, 1]}
  - {type: step, t_s: 10, force_n: [0, 0, -1]}
  - {type: step, t_s: 15, moment_nm: [1, 0, 0]}
  - {type: step, t_s: 20, force_n: [1, 0, 0]}
  - {type: step, t_s: 25, moment_nm: [0, 1, 0]}
  - {type: step, t_s: 30, force_n: [0, 1, 0]}

simulation:
  dt_s: 0.001
  log_rate_hz: 100
  max_position_error_m: 10
