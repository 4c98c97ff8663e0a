# expect: 2
# command: validate
# message: controller.outer.R_diag[0]: got '1e300', expected a finite number in (0, 1e+12]
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer: {R_diag: [1e300, 1e300]}
