# expect: 2
# command: run
# arg: --out
# arg: @SELF@
# message: is a file, not a quadtrack result directory
name: bad_case
reference: {type: hover}
duration_s: 1
