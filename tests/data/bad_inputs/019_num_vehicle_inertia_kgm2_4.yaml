# expect: 2
# command: validate
# message: vehicle.inertia_kgm2
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle:
  inertia_kgm2: 5
