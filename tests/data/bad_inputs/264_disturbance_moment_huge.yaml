# expect: 2
# command: validate
# message: disturbances[0].moment_nm[0]
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, moment_nm: [1e300, 0, 0]}
