# expect: 2
# command: validate
# arg: --set
# arg: sensors.delay_s=1
# message: a delay shorter than the run
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
