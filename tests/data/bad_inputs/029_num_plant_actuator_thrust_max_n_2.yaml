# expect: 2
# command: validate
# message: plant.actuator.thrust_max_n
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  actuator:
    thrust_max_n: -30
