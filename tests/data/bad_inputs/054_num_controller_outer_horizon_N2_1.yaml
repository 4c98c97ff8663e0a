# expect: 2
# command: validate
# message: controller.outer.horizon_N2
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    horizon_N2: 0
