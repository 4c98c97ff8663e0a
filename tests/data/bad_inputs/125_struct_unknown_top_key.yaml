# expect: 2
# command: validate
# message: durationn_s: got an unknown key
name: bad_case
reference: {type: hover}
duration_s: 1
durationn_s: 3
