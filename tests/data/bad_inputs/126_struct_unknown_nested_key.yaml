# expect: 2
# command: validate
# message: vehicle.mass: got an unknown key
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle:
  mass: 1
