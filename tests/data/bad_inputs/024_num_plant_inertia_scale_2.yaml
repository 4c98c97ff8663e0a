# expect: 2
# command: validate
# message: plant.inertia_scale
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  inertia_scale: [1, 1]
