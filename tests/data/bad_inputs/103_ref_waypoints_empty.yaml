# expect: 2
# command: validate
# message: reference.points
name: bad_case
duration_s: 1
reference: {type: waypoints, points: []}
