# expect: 2
# command: validate
# message: plant.mass_scale
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  mass_scale: 0
