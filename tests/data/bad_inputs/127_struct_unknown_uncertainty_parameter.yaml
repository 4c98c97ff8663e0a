# expect: 2
# command: validate
# message: uncertainty.parameters.weight
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters:
    weight: [0.6, 1.4]
