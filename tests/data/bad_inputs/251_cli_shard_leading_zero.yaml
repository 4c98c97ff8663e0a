# expect: 2
# command: sweep
# arg: --shard
# arg: 01/2
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --shard 01/2
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
