# expect: 2
# command: validate
# message: reference.spline: got an unknown key
name: bad_case
duration_s: 1
reference: {type: helix, spline: minimum_snap}
