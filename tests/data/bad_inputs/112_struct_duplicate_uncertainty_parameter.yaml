# expect: 2
# command: validate
# message: uncertainty.parameters.mass: given twice
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters:
    mass: [0.6, 1.4]
    mass: [0.6, 1.4]
