# expect: 2
# command: validate
# message: controller.cascade_pid.bandwidth_radps
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  cascade_pid:
    bandwidth_radps: 0
