# Parallel two-finger gripper for the simulator tests: a palm box and two box fingers on prismatic
# joints, the right finger mimics the left (linear, exact). Every number is chosen so that the
# expected grasp can be computed by hand (see tests/data/sim/gripper_box.plan.json).
schema: eegrasp/profile@1
name: gripper
description: analytic parallel gripper (tests only)
kinematics:
  root: palm
  links:
    - name: palm
      collision:
      - box: {size: [0.08, 0.12, 0.02]}
    - name: left_finger
      collision:
      - box: {size: [0.02, 0.01, 0.08]}
    - name: right_finger
      collision:
      - box: {size: [0.02, 0.01, 0.08]}
  joints:
    - name: left
      type: prismatic
      parent: palm
      child: left_finger
      origin: {xyz: [0, 0.05, 0.05]}
      axis: [0, -1, 0]
      limits: {lower: 0.0, upper: 0.04, velocity: 0.1, effort: 50}
    - name: right
      type: prismatic
      parent: palm
      child: right_finger
      origin: {xyz: [0, -0.05, 0.05]}
      axis: [0, 1, 0]
      limits: {lower: 0.0, upper: 0.04, velocity: 0.1, effort: 50}
      mimic: {joint: left, multiplier: 1.0, offset: 0.0}
fingers:
  - {name: left, tip: left_finger, contact: {link: left_finger, offset: [0, -0.005, 0.01]}}
  - {name: right, tip: right_finger, contact: {link: right_finger, offset: [0, 0.005, 0.01]}}
opposing_finger: right
defaults:
  friction: 0.5
  stiffness: 400.0      # N/m of motor position error
  torque_limit: 50.0    # N
actuators:
  - {name: left}
