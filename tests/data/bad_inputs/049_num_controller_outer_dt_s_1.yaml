# expect: 2
# command: validate
# message: controller.outer.dt_s
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    dt_s: 0
