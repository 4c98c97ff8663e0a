# expect: 2
# command: validate
# message: thrust-to-weight
name: bad_case
reference: {type: hover}
duration_s: 1
plant: {mass_scale: 3}
