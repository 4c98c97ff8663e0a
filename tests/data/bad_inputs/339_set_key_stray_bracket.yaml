# expect: 2
# command: validate
# arg: --set
# arg: reference.points]=1
# message: --set reference.points]=1: 'points]' is not a key
name: bad_case
duration_s: 1
reference: {type: waypoints, points: [{t_s: 0, position_m: [0, 0, 1]}]}
