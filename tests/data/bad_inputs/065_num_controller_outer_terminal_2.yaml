# expect: 2
# command: validate
# message: controller.outer.terminal
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    terminal: 5
