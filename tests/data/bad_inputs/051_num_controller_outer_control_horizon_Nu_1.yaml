# expect: 2
# command: validate
# message: controller.outer.control_horizon_Nu
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    control_horizon_Nu: 0
