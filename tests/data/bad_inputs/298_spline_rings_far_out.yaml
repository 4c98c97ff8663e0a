# expect: 2
# command: validate
# message: expected a path within 1000000 m
name: bad_case
reference: {type: waypoints, points: [{t_s: 0, position_m: [0, 0, 1]}, {t_s: 0.5, position_m: [0, 0, 1]}, {t_s: 0.5005, position_m: [1000000, 0, 1]}]}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
