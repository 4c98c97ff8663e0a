# RotorPy's ThreeDCircularTraj with yaw_bool (rotorpy/trajectories/circular_traj.py at 9b760b8): a 1 m
# circle at 0.2 Hz about the origin in the horizontal plane, yaw swinging 0.4π sin(2.5 t) (±72°, up to
# 3.14 rad/s), on the hummingbird preset (RotorPy's AscTec Hummingbird), started at rest on the circle's
# first point. docs/YAW_TRACKING.md flies it with aerodynamics off and on (--set vehicle.aero.enabled=true)
# for the paper's controller (with `quadtrack design --write`'s weights) beside geometric_se3.
# RotorPy's own yaw_ddot has the sign of yaw; here the yaw acceleration is the swing's true second derivative.
name: rotorpy_yaw_circle
duration_s: 10
vehicle: {preset: hummingbird}
initial_state: {position_m: [1, 0, 0]}
reference:
  type: circle3d
  center_m: [0, 0]
  radius_m: 1
  angular_rate_radps: 1.2566370614359172   # 2π · 0.2 Hz
  z0_m: 0
  z_amplitude_m: 0
  yaw_rad: 0
  yaw_swing_rad: 1.2566370614359172        # 0.4π
  yaw_swing_rate_radps: 2.5
controller:
  type: underactuated_hinf
simulation: {dt_s: 0.001, log_rate_hz: 100}
metrics: {window_s: [2, 10]}
