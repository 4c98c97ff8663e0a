# expect: 2
# command: validate
# message: disturbances[0].force_n
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: dryden, force_n: [1, 0, 0]}
