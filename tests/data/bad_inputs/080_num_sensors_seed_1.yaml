# expect: 2
# command: validate
# message: sensors.seed
name: bad_case
reference: {type: hover}
duration_s: 1
sensors:
  seed: -1
