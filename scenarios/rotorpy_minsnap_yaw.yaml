# scenarios/rotorpy_minsnap.yaml with a yaw at every waypoint (MinSnap's yaw_angles, which RotorPy's data
# collection example draws per waypoint): 0, +72°, −72°, +72°, 0, our values, the yaw circle's ±0.4π. The yaw is the same
# minimum-snap spline as the position (reference.spline: minimum_snap), at rest at both ends, so its rate
# peaks between the points (3.4 rad/s) and is zero at the start. Otherwise scenarios/rotorpy_minsnap.yaml.
# docs/YAW_TRACKING.md flies it with aerodynamics off and on.
name: rotorpy_minsnap_yaw
duration_s: 8
vehicle: {preset: hummingbird}
initial_state: {position_m: [0, 0, 0]}
reference:
  type: waypoints
  points:
    - {t_s: 0, position_m: [0, 0, 0], yaw_rad: 0}
    - {t_s: 1.224744871391589, position_m: [1, 0.5, 0.5], yaw_rad: 1.2566370614359172}
    - {t_s: 2.449489742783178, position_m: [0, 1, 1], yaw_rad: -1.2566370614359172}
    - {t_s: 3.674234614174767, position_m: [-1, 0.5, 0.5], yaw_rad: 1.2566370614359172}
    - {t_s: 4.898979485566356, position_m: [0, 0, 0], yaw_rad: 0}
  spline: minimum_snap
  yaw_rad: 0
controller:
  type: underactuated_hinf
simulation: {dt_s: 0.001, log_rate_hz: 100}
metrics: {window_s: [2, 8]}
