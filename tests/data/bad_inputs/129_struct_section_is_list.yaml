# expect: 2
# command: validate
# message: vehicle: got
name: bad_case
reference: {type: hover}
duration_s: 1
vehicle: [1, 2]
