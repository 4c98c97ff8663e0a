# RotorPy's MinSnap (rotorpy/trajectories/minsnap.py at 9b760b8) through the waypoints of quadtrack's
# python/examples/rotorpy_environment.py, which flies RotorPy's Environment: MinSnap's time allocation
# (each segment's length over v_avg = 1 m/s: four segments of √1.5 ≈ 1.2247 s), through quadtrack's minimum-snap spline (reference.spline: minimum_snap), which is
# MinSnap's polynomial: degree 7, zero velocity, acceleration and jerk at both ends, held at the last point
# (tests/outputs/test_minsnap_oracle.py solves MinSnap's problem with cvxopt and compares); yaw 0 as
# MinSnap's default. On the hummingbird preset.
# docs/YAW_TRACKING.md flies it with aerodynamics off and on, and with the circle's yaw swing on top
# (--set reference.yaw_swing_rad=1.2566370614359172 --set reference.yaw_swing_rate_radps=2.5).
name: rotorpy_minsnap
duration_s: 8
vehicle: {preset: hummingbird}
initial_state: {position_m: [0, 0, 0]}
reference:
  type: waypoints
  points:
    - {t_s: 0, position_m: [0, 0, 0]}
    - {t_s: 1.224744871391589, position_m: [1, 0.5, 0.5]}
    - {t_s: 2.449489742783178, position_m: [0, 1, 1]}
    - {t_s: 3.674234614174767, position_m: [-1, 0.5, 0.5]}
    - {t_s: 4.898979485566356, position_m: [0, 0, 0]}
  spline: minimum_snap
  yaw_rad: 0
controller:
  type: underactuated_hinf
simulation: {dt_s: 0.001, log_rate_hz: 100}
metrics: {window_s: [2, 8]}
