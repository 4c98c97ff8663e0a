# expect: 2
# command: validate
# message: name:
name: "-rf"
reference: {type: hover}
