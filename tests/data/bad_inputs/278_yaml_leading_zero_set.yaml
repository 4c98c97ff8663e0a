# expect: 2
# command: validate
# arg: --set
# arg: simulation.log_rate_hz=0100
# message: leading zero
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
