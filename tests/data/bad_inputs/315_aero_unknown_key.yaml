# expect: 2
# command: validate
# message: vehicle.aero.drag
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {aero: {drag: 0.1}}
