# expect: 2
# command: validate
# arg: --set
# arg: controller.type=cascade_pid
# arg: --set
# arg: controller.outer.dt_s=0.05
# message: controller.outer.dt_s
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
