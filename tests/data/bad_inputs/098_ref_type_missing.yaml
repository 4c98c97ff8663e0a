# expect: 2
# command: validate
# message: reference.type
name: bad_case
duration_s: 1
reference: {radius_m: 1}
