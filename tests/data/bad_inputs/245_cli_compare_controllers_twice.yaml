# expect: 2
# command: compare
# arg: --controllers
# arg: cascade_pid,cascade_pid
# arg: --no-tune
# arg: --no-figures
# arg: --out
# arg: @OUT@
# message: named twice
name: bad_case
reference: {type: hover}
duration_s: 1
