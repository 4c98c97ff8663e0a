# expect: 2
# command: validate
# message: plant.actuator.rotor_thrust_max_n
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  actuator: {mode: rotors, rotor_thrust_min_n: 5, rotor_thrust_max_n: 5}
