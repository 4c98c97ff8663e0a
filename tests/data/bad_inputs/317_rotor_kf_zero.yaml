# expect: 2
# command: validate
# message: plant.actuator.rotors[0].thrust_coefficient_n_s2
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {preset: hummingbird}
plant: {actuator: {rotors: [{position_m: [0.1, 0.1, 0], direction: 1, thrust_coefficient_n_s2: 0}, {position_m: [0.1, -0.1, 0], direction: -1}, {position_m: [-0.1, -0.1, 0], direction: 1}, {position_m: [-0.1, 0.1, 0], direction: -1}]}}
