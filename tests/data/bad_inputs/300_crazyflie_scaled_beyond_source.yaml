# expect: 2
# command: validate
# arg: --set
# arg: plant.inertia_scale=[1, 1, 100]
# message: plant.inertia_scale
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
vehicle: {preset: crazyflie2}
