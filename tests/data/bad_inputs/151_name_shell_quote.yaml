# expect: 2
# command: validate
# message: name:
name: "x'; touch PWNED; echo '"
reference: {type: hover}
