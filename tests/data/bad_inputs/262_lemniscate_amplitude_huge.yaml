# expect: 2
# command: validate
# message: reference.amplitude_m[0]
name: bad_case
reference: {type: lemniscate, amplitude_m: [1e200, 1]}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
