# expect: 2
# command: validate
# message: uncertainty.parameters.mass
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [-1, 1]}
