# expect: 2
# command: validate
# message: vehicle.gravity_mps2
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle:
  gravity_mps2: true
