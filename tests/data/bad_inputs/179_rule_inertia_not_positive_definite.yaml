# expect: 2
# command: validate
# message: plant
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  cross_inertia_kgm2: {xy: 0.5}
