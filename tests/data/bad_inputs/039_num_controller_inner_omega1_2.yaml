# expect: 2
# command: validate
# message: controller.inner.omega1
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner:
    omega1: -2
