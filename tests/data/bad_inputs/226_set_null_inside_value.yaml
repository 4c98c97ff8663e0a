# expect: 2
# command: validate
# arg: --set
# arg: vehicle={mass_kg: ~}
# message: vehicle.mass_kg: present with no value
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
