# expect: 2
# command: validate
# message: controller.inner.omega3
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
controller: {type: geometric_se3, inner: {omega3: 2}}
