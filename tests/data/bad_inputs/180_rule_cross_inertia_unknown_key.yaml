# expect: 2
# command: validate
# message: plant.cross_inertia_kgm2.xx
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  cross_inertia_kgm2: {xx: 0.001}
