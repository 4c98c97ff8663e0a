# expect: 2
# command: validate
# message: disturbances[0].altitude_m
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: dryden, altitude_m: 500}
