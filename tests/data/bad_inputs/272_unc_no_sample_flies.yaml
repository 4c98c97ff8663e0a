# expect: 2
# command: validate
# message: none of the 4 samples
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
vehicle: {inertia_kgm2: [0.004, 0.004, 0.008]}
uncertainty: {parameters: {Izz: [1.1, 1.5]}, samples: 4}
