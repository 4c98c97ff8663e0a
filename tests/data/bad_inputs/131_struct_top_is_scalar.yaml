# expect: 2
# command: validate
# message: (top level)
just a sentence
