# expect: 2
# command: validate
# message: uncertainty.samples
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
  samples: 0
