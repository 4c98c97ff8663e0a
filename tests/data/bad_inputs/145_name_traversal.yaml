# expect: 2
# command: validate
# message: name:
name: "../../x"
reference: {type: hover}
