# expect: 2
# command: run
# message: disturbances[0].duration_s
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: ramp, t_s: 1, duration_s: 0, force_n: [1, 0, 0]}
