# expect: 2
# command: validate
# message: name:
name: "."
reference: {type: hover}
