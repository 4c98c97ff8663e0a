# expect: 2
# command: validate
# message: controller.inner.gamma
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner:
    gamma: 0
