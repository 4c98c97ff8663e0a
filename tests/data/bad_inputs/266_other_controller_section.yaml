# expect: 2
# command: validate
# message: controller.cascade_pid.rate_hz: got a setting of cascade_pid
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
controller: {cascade_pid: {rate_hz: 500}}
