# expect: 2
# command: validate
# message: controller.cascade_pid.attitude_rate_hz
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  type: cascade_pid
  cascade_pid: {rate_hz: 1000, attitude_rate_hz: 300}
