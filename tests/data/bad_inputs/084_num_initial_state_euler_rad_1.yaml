# expect: 2
# command: validate
# message: initial_state.euler_rad
name: bad_case
reference: {type: hover}
duration_s: 1
initial_state:
  euler_rad: [1.6, 0, 0]
