# expect: 2
# command: validate
# message: share of the thrust
name: bad_case
reference: {type: hover}
duration_s: 1
plant: {actuator: {mode: rotors, rotors: [{position_m: [0.5, 0.1, 0], direction: 1}, {position_m: [0.5, -0.1, 0], direction: -1}, {position_m: [0.3, -0.1, 0], direction: 1}, {position_m: [0.3, 0.1, 0], direction: -1}]}}
