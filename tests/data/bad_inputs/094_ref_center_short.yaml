# expect: 2
# command: validate
# message: reference.center_m
name: bad_case
duration_s: 1
reference: {type: circle3d, center_m: [1]}
