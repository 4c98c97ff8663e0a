# expect: 2
# command: validate
# message: initial_state.position_m
name: bad_case
reference: {type: hover}
duration_s: 1
initial_state:
  position_m: [0, 0, .nan]
