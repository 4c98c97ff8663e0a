# expect: 2
# command: validate
# message: simulation.log_rate_hz
name: bad_case
reference: {type: hover}
duration_s: 1
simulation: {log_rate_hz: 300}
