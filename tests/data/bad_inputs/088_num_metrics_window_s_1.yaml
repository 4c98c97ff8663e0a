# expect: 2
# command: validate
# message: metrics.window_s
name: bad_case
reference: {type: hover}
duration_s: 1
metrics:
  window_s: [5, 2]
