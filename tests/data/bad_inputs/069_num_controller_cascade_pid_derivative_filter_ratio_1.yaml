# expect: 2
# command: validate
# message: controller.cascade_pid.derivative_filter_ratio
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  cascade_pid:
    derivative_filter_ratio: 0
