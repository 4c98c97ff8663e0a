# expect: 2
# command: validate
# message: reference.radius_m
name: bad_case
duration_s: 1
reference: {type: helix, radius_m: -1}
