# expect: 2
# command: validate
# message: plant.actuator.torque_max_nm
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
  actuator:
    torque_max_nm: [1, 1]
