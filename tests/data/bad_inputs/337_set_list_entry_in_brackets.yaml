# expect: 2
# command: validate
# arg: --set
# arg: reference.points[0].yaw_rad=1
# message: --set reference.points[0].yaw_rad=1: a --set gives a list entry's index as a dotted segment: reference.points.0.yaw_rad=1
name: bad_case
duration_s: 1
reference: {type: waypoints, points: [{t_s: 0, position_m: [0, 0, 1]}, {t_s: 1, position_m: [1, 0, 1]}]}
