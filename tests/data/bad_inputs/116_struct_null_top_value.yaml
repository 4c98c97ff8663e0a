# expect: 2
# command: validate
# message: description: present with no value
name: bad_case
reference: {type: hover}
duration_s: 1
description:
