# expect: 2
# command: validate
# message: uncertainty.parameters
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty: {parameters: {}}
