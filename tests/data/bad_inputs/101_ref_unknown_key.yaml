# expect: 2
# command: validate
# message: reference.speed
name: bad_case
duration_s: 1
reference: {type: hover, speed: 3}
