# expect: 2
# command: validate
# message: reference.position_m
name: bad_case
duration_s: 1
reference: {type: hover, position_m: [0, 0, inf]}
