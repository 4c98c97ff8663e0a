# expect: 2
# command: validate
# message: name:
name: "a/b"
reference: {type: hover}
