# expect: 2
# command: validate
# message: name:
name: "café"
reference: {type: hover}
