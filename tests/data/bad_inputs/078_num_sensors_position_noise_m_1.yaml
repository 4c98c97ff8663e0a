# expect: 2
# command: validate
# message: sensors.position_noise_m
name: bad_case
reference: {type: hover}
duration_s: 1
sensors:
  position_noise_m: -0.1
