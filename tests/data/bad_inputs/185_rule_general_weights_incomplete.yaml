# expect: 2
# command: validate
# message: controller.inner.weights
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner:
    weights: {gamma: 2}
