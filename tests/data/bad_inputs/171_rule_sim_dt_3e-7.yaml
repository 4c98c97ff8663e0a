# expect: 2
# command: validate
# message: got 3e-07
name: bad_case
reference: {type: hover}
duration_s: 1
simulation: {dt_s: 3e-7}
