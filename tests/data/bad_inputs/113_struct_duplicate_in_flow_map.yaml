# expect: 2
# command: validate
# message: reference.type: given twice
name: bad_case
reference: {type: hover, type: helix}
