# expect: 2
# command: validate
# message: controller.outer: the controller cannot be built
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer: {R_diag: [1e300, 1e300]}
