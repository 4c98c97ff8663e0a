# expect: 2
# command: validate
# message: controller.inner.rate_hz
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner:
    rate_hz: 0
