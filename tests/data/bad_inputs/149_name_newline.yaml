# expect: 2
# command: validate
# message: name:
name: "a\nb"
reference: {type: hover}
