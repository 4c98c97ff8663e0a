# expect: 2
# command: sweep
# arg: --out
# arg: @OUT@
# arg: --no-figures
# message: no uncertainty section
name: bad_case
reference: {type: hover}
duration_s: 1
