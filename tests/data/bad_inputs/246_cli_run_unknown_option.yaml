# expect: 2
# command: run
# arg: --bogus
# message: --bogus
name: bad_case
reference: {type: hover}
duration_s: 1
