# expect: 2
# command: validate
# message: controller.outer.prefilter_bandwidth_radps
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    prefilter_bandwidth_radps: 0
