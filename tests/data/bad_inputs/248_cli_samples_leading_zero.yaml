# expect: 2
# command: sweep
# arg: --samples
# arg: 010
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --samples: expected a whole decimal number, got '010'
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
