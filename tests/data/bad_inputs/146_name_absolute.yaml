# expect: 2
# command: validate
# message: name:
name: "/tmp/quadtrack_abs"
reference: {type: hover}
