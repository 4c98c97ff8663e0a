# expect: 2
# command: validate
# message: controller.outer.max_tilt_rad
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    max_tilt_rad: -0.5
