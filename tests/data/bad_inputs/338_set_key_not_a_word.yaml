# expect: 2
# command: validate
# arg: --set
# arg: reference.typé=hover
# message: --set reference.typ\u00e9=hover: 'typ\u00e9' is not a key: keys are letters, digits and underscores
name: bad_case
duration_s: 1
reference: {type: hover}
