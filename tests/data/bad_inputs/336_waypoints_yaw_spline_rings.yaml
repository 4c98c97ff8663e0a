# expect: 2
# command: validate
# message: reference.points: the spline through their yaw_rad is
name: bad_case
duration_s: 2
reference: {type: waypoints, spline: minimum_snap, points: [{t_s: 0, position_m: [0, 0, 1], yaw_rad: 0}, {t_s: 0.5, position_m: [0, 0, 1], yaw_rad: 1}, {t_s: 0.500000001, position_m: [0, 0, 1], yaw_rad: 0}]}
