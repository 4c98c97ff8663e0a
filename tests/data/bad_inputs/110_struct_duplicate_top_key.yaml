# expect: 2
# command: validate
# message: duration_s: given twice
name: bad_case
reference: {type: hover}
duration_s: 1
duration_s: 2
