# expect: 2
# command: validate
# message: initial_state.velocity_mps
name: bad_case
reference: {type: hover}
duration_s: 1
initial_state:
  velocity_mps: [1, 2, 3, 4]
