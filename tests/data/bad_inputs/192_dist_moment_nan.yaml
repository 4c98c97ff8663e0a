# expect: 2
# command: validate
# message: disturbances[0].moment_nm
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, moment_nm: [.nan, 0, 0]}
