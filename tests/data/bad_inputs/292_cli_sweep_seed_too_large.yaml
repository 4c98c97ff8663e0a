# expect: 2
# command: sweep
# arg: --seed
# arg: 2147483648
# arg: --out
# arg: @OUT@
# message: --seed: got '2147483648', expected an integer in [0, 2147483647]
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
