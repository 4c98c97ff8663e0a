# expect: 2
# command: validate
# message: disturbances: got
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances: {t_s: 1}
