# expect: 2
# command: validate
# message: vehicle.aero.enabled
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {preset: hummingbird, aero: {enabled: true}}
plant: {actuator: {mode: wrench}}
