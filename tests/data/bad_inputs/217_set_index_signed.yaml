# expect: 2
# command: validate
# arg: --set
# arg: disturbances.+0.t_s=1
# message: must be an index into a list
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
