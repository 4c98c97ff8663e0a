# expect: 2
# command: validate
# message: plant.actuator.rotors
name: bad_case
reference: {type: hover}
duration_s: 1
plant: {actuator: {mode: wrench, rotors: [{position_m: [0.1, 0.1, 0], direction: 1}, {position_m: [0.1, -0.1, 0], direction: -1}, {position_m: [-0.1, -0.1, 0], direction: 1}, {position_m: [-0.1, 0.1, 0], direction: -1}]}}
