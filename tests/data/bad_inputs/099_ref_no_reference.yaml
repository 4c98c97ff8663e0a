# expect: 2
# command: validate
# message: reference: got nothing
name: bad_case
duration_s: 1
description: no reference here
