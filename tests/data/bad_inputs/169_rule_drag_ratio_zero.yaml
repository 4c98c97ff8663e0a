# expect: 2
# command: validate
# message: plant.actuator.drag_to_thrust_m
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  actuator: {mode: rotors, drag_to_thrust_m: 0}
