# expect: 2
# command: validate
# arg: --set
# arg: initial_state.euler_rad=[0, 1.5707963267, 0]
# message: initial_state.euler_rad
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
