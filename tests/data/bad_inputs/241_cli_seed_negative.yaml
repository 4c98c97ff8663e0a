# expect: 2
# command: sweep
# arg: --seed
# arg: -5
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --seed
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
