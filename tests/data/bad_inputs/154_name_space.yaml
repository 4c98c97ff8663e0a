# expect: 2
# command: validate
# message: name:
name: "my run"
reference: {type: hover}
