# expect: 2
# command: validate
# message: plant.cross_inertia_kgm2 is zero
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
uncertainty: {parameters: {cross_inertia: [0.5, 2]}}
