# expect: 2
# command: validate
# message: controller.inner.omega3
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner:
    omega3: x
