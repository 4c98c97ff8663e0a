# expect: 2
# command: validate
# arg: --set
# arg: duration_s=1.0005
# message: a whole number of simulation steps
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
