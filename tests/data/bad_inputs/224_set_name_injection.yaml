# expect: 2
# command: validate
# arg: --set
# arg: name=x'; touch PWNED; echo '
# message: --set name=x'; touch PWNED
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
