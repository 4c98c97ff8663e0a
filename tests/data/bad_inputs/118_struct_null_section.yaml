# expect: 2
# command: validate
# message: plant: present with no value
name: bad_case
reference: {type: hover}
duration_s: 1
plant:
