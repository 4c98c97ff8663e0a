# expect: 2
# command: validate
# arg: --set
# arg: vehicle.arm_length_m=1e-300
# message: vehicle.arm_length_m
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
