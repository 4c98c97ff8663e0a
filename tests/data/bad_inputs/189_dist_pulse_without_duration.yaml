# expect: 2
# command: validate
# message: disturbances[0].duration_s
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: pulse, t_s: 1, force_n: [1, 0, 0]}
