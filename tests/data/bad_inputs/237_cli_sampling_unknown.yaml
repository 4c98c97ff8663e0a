# expect: 2
# command: sweep
# arg: --sampling
# arg: sobol
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: --sampling sobol
name: bad_case
reference: {type: hover}
duration_s: 1
uncertainty:
  parameters: {mass: [0.6, 1.4]}
