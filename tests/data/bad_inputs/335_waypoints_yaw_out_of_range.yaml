# expect: 2
# command: validate
# message: reference.points[1].yaw_rad: got '1e9', expected a finite number in [-1000, 1000] [rad]
name: bad_case
duration_s: 1
reference: {type: waypoints, points: [{t_s: 0, position_m: [0, 0, 0], yaw_rad: 0}, {t_s: 1, position_m: [1, 0, 0], yaw_rad: 1e9}]}
