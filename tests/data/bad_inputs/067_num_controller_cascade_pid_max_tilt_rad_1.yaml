# expect: 2
# command: validate
# message: controller.cascade_pid.max_tilt_rad
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  cascade_pid:
    max_tilt_rad: 2
