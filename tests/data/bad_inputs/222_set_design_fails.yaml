# expect: 2
# command: validate
# arg: --set
# arg: controller.outer.R_diag=[1e300,1e300]
# message: --set controller.outer.R_diag=[1e300,1e300]: controller.outer.R_diag[0]
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
