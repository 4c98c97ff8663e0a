# expect: 2
# command: sweep
# arg: --threads
# arg: 257
# arg: --out
# arg: @OUT@
# message: --threads: got '257'
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
