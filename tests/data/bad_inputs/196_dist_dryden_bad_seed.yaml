# expect: 2
# command: validate
# message: disturbances[0].seed
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: dryden, seed: -4}
