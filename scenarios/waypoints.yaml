# A timed tour of four waypoints through a C4 minimum-jerk spline, on the nominal vehicle in rotor mode.
# An example of a user scenario, not a paper experiment.
name: waypoints
duration_s: 25
plant:
  actuator: {mode: rotors, layout: x, rotor_thrust_max_n: 5.0, motor_time_constant_s: 0.02, drag_to_thrust_m: 0.016}
initial_state: {position_m: [0, 0, 1]}
reference:
  type: waypoints
  points:
    - {t_s: 0,  position_m: [0, 0, 1]}
    - {t_s: 5,  position_m: [1, 0, 1.5]}
    - {t_s: 10, position_m: [1, 1, 2]}
    - {t_s: 15, position_m: [0, 1, 1.5]}
    - {t_s: 20, position_m: [0, 0, 1]}
  yaw_rad: 0
