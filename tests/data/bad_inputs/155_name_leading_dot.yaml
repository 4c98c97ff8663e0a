# expect: 2
# command: validate
# message: name:
name: ".hidden"
reference: {type: hover}
