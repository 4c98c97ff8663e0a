# expect: 2
# command: validate
# message: controller.inner.gamma
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  inner: {omega_u: 2, gamma: 1.5}
