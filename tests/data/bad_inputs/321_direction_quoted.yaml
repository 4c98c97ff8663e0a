# expect: 2
# command: validate
# message: plant.actuator.rotors[0].direction: got '1', expected +1
name: bad_case
reference: {type: hover}
duration_s: 1
plant: {actuator: {mode: rotors, rotors: [{position_m: [0.1, 0.1, 0], direction: "1"}, {position_m: [0.1, -0.1, 0], direction: -1}, {position_m: [-0.1, -0.1, 0], direction: 1}, {position_m: [-0.1, 0.1, 0], direction: -1}]}}
