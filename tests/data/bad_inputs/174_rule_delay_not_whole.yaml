# expect: 2
# command: validate
# message: sensors.delay_s
name: bad_case
reference: {type: hover}
duration_s: 1
sensors: {delay_s: 0.0005}
