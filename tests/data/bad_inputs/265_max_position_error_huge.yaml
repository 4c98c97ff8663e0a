# expect: 2
# command: validate
# arg: --set
# arg: simulation.max_position_error_m=1e300
# message: simulation.max_position_error_m
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
