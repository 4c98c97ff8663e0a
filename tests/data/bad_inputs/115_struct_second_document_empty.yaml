# expect: 2
# command: validate
# message: a second YAML document
name: bad_case
reference: {type: hover}
duration_s: 1
---
