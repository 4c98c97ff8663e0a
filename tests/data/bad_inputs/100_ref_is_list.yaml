# expect: 2
# command: validate
# message: reference
name: bad_case
duration_s: 1
reference: [hover]
