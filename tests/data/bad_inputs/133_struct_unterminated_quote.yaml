# expect: 2
# command: validate
# message: malformed YAML
name: bad_case
reference: {type: hover}
duration_s: 1
description: "open
