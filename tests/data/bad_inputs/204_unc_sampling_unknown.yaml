# expect: 2
# command: validate
# message: uncertainty.sampling
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
  sampling: sobol
