# expect: 2
# command: validate
# message: simulation.dt_s
name: bad_case
reference: {type: hover}
duration_s: 1
simulation:
  dt_s: 0
