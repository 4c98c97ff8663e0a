# expect: 2
# command: validate
# message: wrench mode
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
uncertainty: {parameters: {motor_time_constant: [0.5, 2]}}
