# expect: 2
# command: validate
# message: reference
# nothing here
