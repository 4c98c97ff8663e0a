# expect: 2
# command: validate
# message: name:
name: "a\0b"
reference: {type: hover}
