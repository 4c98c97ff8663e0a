# A figure-eight at 1.5 m on the paper's vehicle with +20 % mass and inertia, a wind-like force step and
# a roll-moment pulse. An example of a user scenario, not a paper experiment.
name: lemniscate
duration_s: 30
plant:
  mass_scale: 1.2
  inertia_scale: 1.2
  cross_inertia_kgm2: {xy: 0.0001, xz: 0.00008, yz: 0.00006}
initial_state: {position_m: [0, 0, 1.5], euler_rad: [0, 0, 0]}
reference:
  type: lemniscate
  center_m: [0, 0, 1.5]
  amplitude_m: [1.0, 0.5]
  angular_rate_radps: 0.4
  yaw_rad: 0
disturbances:
  - {type: ramp, t_s: 8, duration_s: 4, force_n: [0.5, 0.3, 0]}
  - {type: pulse, t_s: 18, duration_s: 1, moment_nm: [0.3, 0, 0]}
