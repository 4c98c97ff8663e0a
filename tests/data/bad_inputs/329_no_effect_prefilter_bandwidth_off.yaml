# expect: 2
# command: validate
# message: controller.outer.prefilter_bandwidth_radps: got '5', expected nothing here: it has no effect with prefilter: false
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    prefilter: false
    prefilter_bandwidth_radps: 5
