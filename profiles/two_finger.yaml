# A small parallel-jaw gripper: one motor drives both jaws through a linear coupling
# (the right jaw mimics the left), each jaw carrying a rubber pad. Stroke 0-47 mm per jaw:
# the pads meet at 45 mm, so a fully closed gripper pinches its own pads.
# Prismatic actuator: position in m, stiffness in N/m, "torque" limits in N.
schema: eegrasp/profile@1
name: two_finger
description: parallel two-finger gripper, 100 mm opening, one motor
kinematics:
  root: palm
  links:
    - name: palm
      collision:
        - box: {size: [0.06, 0.13, 0.03]}
          origin: {xyz: [0.0, 0.0, 0.015]}
    - name: left_jaw
      collision:
        - box: {size: [0.02, 0.01, 0.08]}
          origin: {xyz: [0.0, 0.005, 0.04]}
    - name: left_pad
      collision:
        - box: {size: [0.02, 0.004, 0.03]}
          origin: {xyz: [0.0, -0.002, 0.0]}
    - name: right_jaw
      collision:
        - box: {size: [0.02, 0.01, 0.08]}
          origin: {xyz: [0.0, -0.005, 0.04]}
    - name: right_pad
      collision:
        - box: {size: [0.02, 0.004, 0.03]}
          origin: {xyz: [0.0, 0.002, 0.0]}
  joints:
    - name: left_slide
      type: prismatic
      parent: palm
      child: left_jaw
      origin: {xyz: [0.0, 0.049, 0.03]}
      axis: [0.0, -1.0, 0.0]
      limits: {lower: 0.0, upper: 0.047, velocity: 0.1, effort: 40.0}
    - name: right_slide
      type: prismatic
      parent: palm
      child: right_jaw
      origin: {xyz: [0.0, -0.049, 0.03]}
      axis: [0.0, 1.0, 0.0]
      limits: {lower: 0.0, upper: 0.047, velocity: 0.1, effort: 40.0}
      mimic: {joint: left_slide, multiplier: 1.0, offset: 0.0}
    - name: left_pad_mount
      type: fixed
      parent: left_jaw
      child: left_pad
      origin: {xyz: [0.0, 0.0, 0.065]}
    - name: right_pad_mount
      type: fixed
      parent: right_jaw
      child: right_pad
      origin: {xyz: [0.0, 0.0, 0.065]}
fingers:
  # contact point: the centre of each pad's inner face
  - {name: left, tip: left_pad, contact: {link: left_pad, offset: [0.0, -0.004, 0.0]}}
  - {name: right, tip: right_pad, contact: {link: right_pad, offset: [0.0, 0.004, 0.0]}}
opposing_finger: right
defaults:
  friction: 0.8
  torsion_friction: 0.003
  force_limit: 40.0
actuators:
  - {name: left_slide, stiffness: 2000.0, torque_limit: 40.0, torque_peak: 60.0}
