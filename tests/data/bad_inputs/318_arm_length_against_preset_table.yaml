# expect: 2
# command: validate
# arg: --set
# arg: vehicle.arm_length_m=0.3
# message: vehicle.arm_length_m: got '0.3', expected the rotor table's hub distance 0.17 m
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {preset: hummingbird}
