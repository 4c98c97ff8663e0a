# expect: 2
# command: validate
# message: controller.outer.Q_diag
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    Q_diag: [1, 1, 1]
