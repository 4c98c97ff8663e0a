# expect: 2
# command: validate
# arg: --set
# arg: vehicle.arm_length_m=1e300
# message: [0.001, 100]
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
