# expect: 2
# command: validate
# message: disturbances[0].type
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: gust}
