# expect: 2
# command: validate
# message: (top level)
- name: x
- reference: {type: hover}
