# expect: 2
# command: validate
# arg: --set
# arg: vehicle.mass_kg=.nan
# message: --set vehicle.mass_kg=.nan: vehicle.mass_kg
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
