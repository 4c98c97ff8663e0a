# expect: 2
# command: validate
# message: initial_state.euler_rad
name: bad_case
reference: {type: hover}
duration_s: 1
initial_state:
  euler_rad: [0, 0, 1e9]
