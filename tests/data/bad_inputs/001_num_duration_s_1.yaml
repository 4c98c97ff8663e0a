# expect: 2
# command: validate
# message: duration_s
name: bad_case
reference: {type: hover}
duration_s: -1
