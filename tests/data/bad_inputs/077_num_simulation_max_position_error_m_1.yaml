# expect: 2
# command: validate
# message: simulation.max_position_error_m
name: bad_case
reference: {type: hover}
duration_s: 1
simulation:
  max_position_error_m: 0
