# expect: 2
# command: validate
# message: vehicle.mass_kg
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle:
  mass_kg: -1
