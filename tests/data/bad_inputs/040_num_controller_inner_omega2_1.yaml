# expect: 2
# command: validate
# message: controller.inner.omega2
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner:
    omega2: -1
