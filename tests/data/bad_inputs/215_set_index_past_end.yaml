# expect: 2
# command: validate
# arg: --set
# arg: disturbances.3.t_s=1
# message: is past the end of a list of 1
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
