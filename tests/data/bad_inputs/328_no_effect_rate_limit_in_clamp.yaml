# expect: 2
# command: validate
# message: controller.outer.max_accel_rate_mps3: got '20', expected nothing here: it has no effect with tilt_handling: clamp
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    max_accel_rate_mps3: 20
