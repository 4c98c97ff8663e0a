# expect: 2
# command: sweep
# arg: --samples
# arg: 0
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --samples
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
