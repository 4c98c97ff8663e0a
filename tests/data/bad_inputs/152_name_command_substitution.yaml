# expect: 2
# command: validate
# message: name:
name: "$(touch PWNED)"
reference: {type: hover}
