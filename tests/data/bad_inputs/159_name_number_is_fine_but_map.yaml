# expect: 2
# command: validate
# message: name:
name: {a: 1}
reference: {type: hover}
