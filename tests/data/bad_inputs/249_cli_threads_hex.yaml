# expect: 2
# command: sweep
# arg: --threads
# arg: 0x2
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --threads: expected a whole decimal number, got '0x2'
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
