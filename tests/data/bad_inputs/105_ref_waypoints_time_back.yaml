# expect: 2
# command: validate
# message: reference.points[1].t_s
name: bad_case
duration_s: 1
reference: {type: waypoints, points: [{t_s: 2, position_m: [0,0,1]}, {t_s: 1, position_m: [1,0,1]}]}
