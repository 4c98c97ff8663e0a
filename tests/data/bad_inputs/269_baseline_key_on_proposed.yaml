# expect: 2
# command: validate
# arg: --set
# arg: controller.outer.R_z=1
# message: fully_actuated_hinf_mpcxyz
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
