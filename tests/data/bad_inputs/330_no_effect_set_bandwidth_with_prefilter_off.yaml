# expect: 2
# command: validate
# arg: --set
# arg: controller.outer.prefilter_bandwidth_radps=5
# message: --set controller.outer.prefilter_bandwidth_radps=5: controller.outer.prefilter_bandwidth_radps: got '5', expected nothing here
# A --set of a key the mode does not read is refused even when the file switched the mode off.
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    prefilter: false
