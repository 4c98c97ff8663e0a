# expect: 2
# command: validate
# message: vehicle.arm_length_m
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle:
  arm_length_m: -.inf
