# expect: 2
# command: validate
# message: vehicle.aero.rotor_drag_n_s2_per_m
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {aero: {rotor_drag_n_s2_per_m: 5}}
