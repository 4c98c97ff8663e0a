# expect: 2
# command: validate
# message: plant: got '5', expected a mapping
name: bad_case
reference: {type: hover}
duration_s: 1
plant: 5
