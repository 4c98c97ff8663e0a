# expect: 2
# command: validate
# message: controller.geometric_se3.attitude_bandwidth_radps
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  geometric_se3:
    attitude_bandwidth_radps: -5
