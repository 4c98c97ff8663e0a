# expect: 2
# command: validate
# message: vehicle.mass_kg: present with no value
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle:
  mass_kg: ~
