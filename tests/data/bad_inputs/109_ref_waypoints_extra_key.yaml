# expect: 2
# command: validate
# message: reference.points[0].yaw
name: bad_case
duration_s: 1
reference: {type: waypoints, points: [{t_s: 0, position_m: [0, 0, 1], yaw: 1}]}
