# expect: 2
# command: validate
# message: controller.cascade_pid.rate_hz
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  cascade_pid:
    rate_hz: -1
