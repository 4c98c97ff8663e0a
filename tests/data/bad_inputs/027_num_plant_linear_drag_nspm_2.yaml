# expect: 2
# command: validate
# message: plant.linear_drag_nspm
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  linear_drag_nspm: [0, 0]
