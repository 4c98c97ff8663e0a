# expect: 2
# command: validate
# message: vehicle.aero.parasitic_drag_n_s2_per_m2
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {aero: {parasitic_drag_n_s2_per_m2: [0.01, -0.01, 0]}}
