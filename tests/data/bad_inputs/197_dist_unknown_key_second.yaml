# expect: 2
# command: validate
# message: disturbances[1].strength
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1}
  - {type: step, t_s: 2, strength: 3}
