# expect: 2
# command: validate
# message: reference.climb_rate_mps
name: bad_case
duration_s: 1
reference: {type: hover, climb_rate_mps: 1}
