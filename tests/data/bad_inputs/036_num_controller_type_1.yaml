# expect: 2
# command: validate
# message: controller.type
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  type: pid
