# expect: 2
# command: validate
# arg: --set
# arg: controller.outer.horizon_N2=6.0
# message: controller.outer.horizon_N2
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
