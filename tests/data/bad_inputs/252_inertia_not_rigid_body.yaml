# expect: 2
# command: validate
# message: vehicle.inertia_kgm2
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
vehicle: {inertia_kgm2: [0.004, 0.004, 0.0081]}
