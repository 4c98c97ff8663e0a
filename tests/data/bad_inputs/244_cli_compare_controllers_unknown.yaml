# expect: 2
# command: compare
# arg: --controllers
# arg: pid
# arg: --no-tune
# arg: --no-figures
# arg: --out
# arg: @OUT@
# message: --controllers pid
name: bad_case
reference: {type: hover}
duration_s: 1
