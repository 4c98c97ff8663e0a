# expect: 2
# command: validate
# message: controller.outer.tilt_faces: got '8', expected nothing here: it has no effect with tilt_handling: clamp
# The clamp mode reads neither the polygon nor the rate limit: a file that gives them was accepted without a word.
name: bad_case
reference: {type: hover}
duration_s: 1
controller:
  outer:
    tilt_handling: clamp
    tilt_faces: 8
