# expect: 2
# command: validate
# arg: --set
# arg: duration_s=1\n---\n2
# message: more than one YAML document
name: bad_case
reference: {type: hover}
duration_s: 1
disturbances:
  - {type: step, t_s: 1, force_n: [1, 0, 0]}
