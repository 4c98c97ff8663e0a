# expect: 2
# command: validate
# message: reference.amplitude_m
name: bad_case
duration_s: 1
reference: {type: lemniscate, amplitude_m: [1, 2, 3]}
