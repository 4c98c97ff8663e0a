# expect: 2
# command: validate
# message: reference.spline: got 'minimum_snapp', expected one of minimum_jerk|minimum_snap
name: bad_case
duration_s: 1
reference: {type: waypoints, spline: minimum_snapp, points: [{t_s: 0, position_m: [0, 0, 0]}, {t_s: 1, position_m: [1, 0, 0]}]}
