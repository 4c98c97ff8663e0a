# expect: 2
# command: validate
# arg: --set
# arg: duration_s.x=1
# message: is below a value that is not a mapping
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
