# expect: 2
# command: validate
# message: disturbances[0].duration_s
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, duration_s: 2}
