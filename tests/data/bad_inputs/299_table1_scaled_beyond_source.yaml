# expect: 2
# command: validate
# arg: --set
# arg: plant.inertia_scale=[0.001, 0.001, 1000]
# message: 1 % beyond the source's own inertia
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
