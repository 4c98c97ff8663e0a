# expect: 2
# command: validate
# message: controller.outer.R_diag
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    R_diag: [0, 1]
