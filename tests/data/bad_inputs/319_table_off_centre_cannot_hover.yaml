# expect: 2
# command: validate
# message: plant.actuator.rotors: the rotors give at most
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: {preset: crazyflie2}
plant: {actuator: {rotors: [{position_m: [0.001, 0.043, 0], direction: 1}, {position_m: [0.001, -0.043, 0], direction: -1}, {position_m: [-0.085, -0.043, 0], direction: 1}, {position_m: [-0.085, 0.043, 0], direction: -1}]}}
