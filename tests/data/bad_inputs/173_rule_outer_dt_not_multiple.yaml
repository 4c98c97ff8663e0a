# expect: 2
# command: validate
# message: controller.outer.dt_s
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer: {dt_s: 0.0125}
  inner: {rate_hz: 1000}
