# expect: 2
# command: sweep
# arg: --threads
# arg: 0
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --threads
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
