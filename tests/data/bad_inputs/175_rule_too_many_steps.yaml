# expect: 2
# command: validate
# message: at most 1e8 simulation steps
name: bad_case
reference: {type: hover}
duration_s: 1e6
simulation: {dt_s: 0.001}
