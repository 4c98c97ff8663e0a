# expect: 2
# command: validate
# arg: --set
# arg: vehicle.mas_kg=1
# message: --set vehicle.mas_kg=1: vehicle.mas_kg: got an unknown key
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
