# expect: 2
# command: validate
# message: reference.angular_rate_radps
name: bad_case
reference: {type: helix, angular_rate_radps: 1e80}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
