# expect: 2
# command: validate
# message: disturbances[0]
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - 5
