# expect: 2
# command: validate
# message: vehicle.mass\u200b_kg
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
vehicle: {mass​_kg: 1}
