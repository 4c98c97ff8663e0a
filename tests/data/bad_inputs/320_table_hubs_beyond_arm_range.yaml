# expect: 2
# command: validate
# message: vehicle.arm_length_m admits
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {preset: hummingbird}
plant: {actuator: {rotors: [{position_m: [80, 80, 0], direction: 1}, {position_m: [80, -80, 0], direction: -1}, {position_m: [-80, -80, 0], direction: 1}, {position_m: [-80, 80, 0], direction: -1}]}}
