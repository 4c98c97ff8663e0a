# expect: 2
# command: compare
# arg: --controllers
# arg: 
# arg: --no-tune
# arg: --no-figures
# arg: --out
# arg: @OUT@
# message: --controllers '': name at least one controller
name: bad_case
reference: {type: hover}
duration_s: 1
