# expect: 2
# command: validate
# message: a key must be a plain name
name: bad_case
reference: {type: hover}
duration_s: 1
? [a, b]
: 1
