# expect: 2
# command: validate
# message: not UTF-8
name: bad_case
reference: {type: hover}
duration_s: 1
description: À¯
