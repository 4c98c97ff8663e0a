# expect: 2
# command: design
# arg: --authority-fraction
# arg: 2
# message: --authority-fraction: got '2', expected a finite number in (0, 1]
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
