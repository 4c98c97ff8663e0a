# expect: 2
# command: validate
# message: reference.points[0].t_s
name: bad_case
duration_s: 1
reference: {type: waypoints, points: [{position_m: [0, 0, 1]}]}
