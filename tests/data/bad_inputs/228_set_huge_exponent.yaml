# expect: 2
# command: validate
# arg: --set
# arg: vehicle.mass_kg=1e400
# message: --set vehicle.mass_kg=1e400: vehicle.mass_kg
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
