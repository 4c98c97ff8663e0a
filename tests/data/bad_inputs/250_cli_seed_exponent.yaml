# expect: 2
# command: sweep
# arg: --seed
# arg: 1e3
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --seed: expected a whole decimal number, got '1e3'
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
