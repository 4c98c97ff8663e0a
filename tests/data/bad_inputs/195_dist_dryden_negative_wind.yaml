# expect: 2
# command: validate
# message: disturbances[0].wind_speed_20ft_mps
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: dryden, wind_speed_20ft_mps: -3}
