# expect: 2
# command: design
# arg: --authority-fraction
# arg: 0
# message: --authority-fraction: got '0'
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
