# expect: 2
# command: validate
# message: reference.angular_rate_radps
name: bad_case
duration_s: 1
reference: {type: helix, angular_rate_radps: .nan}
