# expect: 2
# command: validate
# message: controller.outer.R_z
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  type: fully_actuated_hinf_mpcxyz
  outer: {R_z: 0}
