# Hover at 1 m with the paper's sustained steps on all six degrees of freedom (1 N, 1 N m), on the paper's
# "more accurate" plant (+40 % mass and inertia, cross inertia, saturated wrench). Used by
# `quadtrack compare` to set controllers side by side on pure disturbance rejection.
name: hover_steps
duration_s: 40
plant:
  mass_scale: 1.4
  inertia_scale: 1.4
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
  actuator: {mode: wrench, thrust_min_n: 0, thrust_max_n: 20, torque_max_nm: [2, 2, 2]}
initial_state: {position_m: [0, 0, 1], euler_rad: [0, 0, 0]}
reference: {type: hover, position_m: [0, 0, 1], yaw_rad: 0}
disturbances:
  - {type: step, t_s: 5,  moment_nm: [0, 0, 1]}
  - {type: step, t_s: 10, force_n: [0, 0, -1]}
  - {type: step, t_s: 15, moment_nm: [1, 0, 0]}
  - {type: step, t_s: 20, force_n: [1, 0, 0]}
  - {type: step, t_s: 25, moment_nm: [0, 1, 0]}
  - {type: step, t_s: 30, force_n: [0, 1, 0]}
