# HERI II (IIT), four tendon-driven under-actuated fingers, one motor each.
# Kinematics transcribed from the ROS End-Effector reference heri_II.urdf (joint origins, axes,
# limits and the nlFunPos couplings, exactly); hand data from the HERI II figures (motor stiffness
# G·η·K_t·K_p/R_M = 138·0.9·0.0418·1/2.62 N·m/rad, rubber-on-steel friction 0.5, 3.3 N·m
# continuous / 5.3 N·m peak). Collision geometry: boxes and cylinders approximating the STL
# phalanges (the fingertip pad is a box capped by a cylinder). Root frame `world` = the palm
# frame of the planner, 15 mm below base_link.
schema: eegrasp/profile@1
name: heri_ii
description: HERI II hand, self-contained profile (palm frame = world)
kinematics:
  root: world
  links:
    - name: world
    - name: base_link
      collision:
      - box: {size: [0.1, 0.12, 0.115]}
        origin: {xyz: [0.0, 0.0, 0.0575]}
    - name: motor_finger1_virtual_link
    - name: motor_finger2_virtual_link
    - name: motor_finger3_virtual_link
    - name: motor_thumb_virtual_link
    - name: SFB1
      collision:
      - box: {size: [0.021, 0.0216, 0.0136]}
        origin: {xyz: [0.006, 0.0, 0.0068]}
    - name: SFB1_1
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: SFP1_2
      collision:
      - box: {size: [0.0285, 0.0263, 0.0232]}
        origin: {xyz: [0.00825, 0.00185, 0.0]}
      - cylinder: {radius: 0.0112, length: 0.0232}
        origin: {xyz: [0.0225, 0.0, 0.0]}
    - name: LFB1
      collision:
      - box: {size: [0.021, 0.0216, 0.0136]}
        origin: {xyz: [0.006, 0.0, 0.0068]}
    - name: LFP1_1
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: LFP1_2
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: LFP1_3
      collision:
      - box: {size: [0.0285, 0.0263, 0.0232]}
        origin: {xyz: [0.00825, 0.00185, 0.0]}
      - cylinder: {radius: 0.0112, length: 0.0232}
        origin: {xyz: [0.0225, 0.0, 0.0]}
    - name: LFB2
      collision:
      - box: {size: [0.021, 0.0216, 0.0136]}
        origin: {xyz: [0.006, 0.0, 0.0068]}
    - name: LFP2_1
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: LFP2_2
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: LFP2_3
      collision:
      - box: {size: [0.0285, 0.0263, 0.0232]}
        origin: {xyz: [0.00825, 0.00185, 0.0]}
      - cylinder: {radius: 0.0112, length: 0.0232}
        origin: {xyz: [0.0225, 0.0, 0.0]}
    - name: LFB3
      collision:
      - box: {size: [0.021, 0.0216, 0.0136]}
        origin: {xyz: [0.006, 0.0, 0.0068]}
    - name: LFP3_1
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: LFP3_2
      collision:
      - box: {size: [0.047, 0.0272, 0.0232]}
        origin: {xyz: [0.0175, 0.0015, 0.0]}
    - name: LFP3_3
      collision:
      - box: {size: [0.0285, 0.0263, 0.0232]}
        origin: {xyz: [0.00825, 0.00185, 0.0]}
      - cylinder: {radius: 0.0112, length: 0.0232}
        origin: {xyz: [0.0225, 0.0, 0.0]}
    - name: LFP3_3_tip
    - name: LFP2_3_tip
    - name: LFP1_3_tip
    - name: SFP1_2_tip
  joints:
    - name: world_base
      type: fixed
      parent: world
      child: base_link
      origin: {xyz: [0, 0, 0.015], rpy: [0, 0, 0]}
    - name: motor_finger1
      type: revolute
      parent: base_link
      child: motor_finger1_virtual_link
      origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
      axis: [1, 0, 0]
      limits: {lower: 0, upper: 0.9, velocity: 1, effort: 10}
    - name: motor_finger2
      type: revolute
      parent: base_link
      child: motor_finger2_virtual_link
      origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
      axis: [1, 0, 0]
      limits: {lower: 0, upper: 0.9, velocity: 1, effort: 10}
    - name: motor_finger3
      type: revolute
      parent: base_link
      child: motor_finger3_virtual_link
      origin: {xyz: [0, 0, 0], rpy: [0, 0, 0]}
      axis: [1, 0, 0]
      limits: {lower: 0, upper: 0.9, velocity: 1, effort: 10}
    - name: motor_thumb
      type: revolute
      parent: base_link
      child: motor_thumb_virtual_link
      origin: {xyz: [7.6421e-05, -0.031634, 0.1213], rpy: [1.5708, -1.5708, 0]}
      axis: [1, 0, 0]
      limits: {lower: 0, upper: 1.3, velocity: 1, effort: 10}
    - name: BASE__SFB1
      type: revolute
      parent: base_link
      child: SFB1
      origin: {xyz: [7.6421e-05, -0.031634, 0.1213], rpy: [1.5708, -1.5708, 0]}
      axis: [0, 0, 1]
      limits: {lower: -0.1, upper: 0.1, velocity: 1, effort: 10}
      passive: true
    - name: SFB1__SFP1_1
      type: revolute
      parent: SFB1
      child: SFB1_1
      origin: {xyz: [0.0211, 0, 0.007], rpy: [1.5708, -0.29671, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_thumb, expression: "0.3378*x^4 + -1.179*x^3 + 1.103*x^2 + 0.7363*x + 0.01468"}
    - name: SFP1_1__SFP1_2
      type: revolute
      parent: SFB1_1
      child: SFP1_2
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_thumb, expression: "-0.3366*x^4 + 1.674*x^3 + -2.506*x^2 + 1.552*x + -0.02812"}
    - name: BASE__LFB1
      type: revolute
      parent: base_link
      child: LFB1
      origin: {xyz: [-0.031002, 0.025903, 0.1213], rpy: [1.5708, -1.5708, 3.1415927]}
      axis: [0, 0, 1]
      limits: {lower: -0.1, upper: 0.1, velocity: 1, effort: 10}
      passive: true
    - name: LFB1__LFP1_1
      type: revolute
      parent: LFB1
      child: LFP1_1
      origin: {xyz: [0.011, 0, 0.007], rpy: [1.5708, -0.29671, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 0.56, velocity: 1, effort: 10}
      mimic: {joint: motor_finger1, expression: "0.08519*2.71828^(-((x-0.9172)/0.1817)^2) + 21500000000000*2.71828^(-((x-32.2)/5.513)^2) + -714900*2.71828^(-((x--17.93)/4.61)^2) + 0.2555*2.71828^(-((x-0.7317)/1.105)^2)"}
    - name: LFP1_1__LFP1_2
      type: revolute
      parent: LFP1_1
      child: LFP1_2
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_finger1, expression: "-0.1028*x^4 + 0.4311*x^3 + -0.6019*x^2 +0.9364*x + -0.01132"}
    - name: LFP1_2__LFP1_3
      type: revolute
      parent: LFP1_2
      child: LFP1_3
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_finger1, expression: "-0.06965*x^5 + 0.4258*x^4 + -0.7659*x^3 +0.3528*x^2 + 0.4078*x + 0.007414"}
    - name: BASE__LFB2
      type: revolute
      parent: base_link
      child: LFB2
      origin: {xyz: [0, 0.031903, 0.1213], rpy: [1.5708, -1.5708, 3.1415927]}
      axis: [0, 0, 1]
      limits: {lower: -0.1, upper: 0.1, velocity: 1, effort: 10}
      passive: true
    - name: LFB2__LFP2_1
      type: revolute
      parent: LFB2
      child: LFP2_1
      origin: {xyz: [0.011, 0, 0.007], rpy: [1.5708, -0.29671, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 0.56, velocity: 1, effort: 10}
      mimic: {joint: motor_finger2, expression: "0.08519*2.71828^(-((x-0.9172)/0.1817)^2) + 21500000000000*2.71828^(-((x-32.2)/5.513)^2) + -714900*2.71828^(-((x--17.93)/4.61)^2) + 0.2555*2.71828^(-((x-0.7317)/1.105)^2)"}
    - name: LFP2_1__LFP2_2
      type: revolute
      parent: LFP2_1
      child: LFP2_2
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_finger2, expression: "-0.1028*x^4 + 0.4311*x^3 + -0.6019*x^2 +0.9364*x + -0.01132"}
    - name: LFP2_2__LFP2_3
      type: revolute
      parent: LFP2_2
      child: LFP2_3
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_finger2, expression: "-0.06965*x^5 + 0.4258*x^4 + -0.7659*x^3 +0.3528*x^2 + 0.4078*x + 0.007414"}
    - name: BASE__LFB3
      type: revolute
      parent: base_link
      child: LFB3
      origin: {xyz: [0.030998, 0.025903, 0.1213], rpy: [1.5708, -1.5708, 3.1415927]}
      axis: [0, 0, 1]
      limits: {lower: -0.1, upper: 0.1, velocity: 1, effort: 10}
      passive: true
    - name: LFB3__LFP3_1
      type: revolute
      parent: LFB3
      child: LFP3_1
      origin: {xyz: [0.011, 0, 0.007], rpy: [1.5708, -0.29671, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 0.56, velocity: 1, effort: 10}
      mimic: {joint: motor_finger3, expression: "0.08519*2.71828^(-((x-0.9172)/0.1817)^2) + 21500000000000*2.71828^(-((x-32.2)/5.513)^2) + -714900*2.71828^(-((x--17.93)/4.61)^2) + 0.2555*2.71828^(-((x-0.7317)/1.105)^2)"}
    - name: LFP3_1__LFP3_2
      type: revolute
      parent: LFP3_1
      child: LFP3_2
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_finger3, expression: "-0.1028*x^4 + 0.4311*x^3 + -0.6019*x^2 +0.9364*x + -0.01132"}
    - name: LFP3_2__LFP3_3
      type: revolute
      parent: LFP3_2
      child: LFP3_3
      origin: {xyz: [0.035, 0, 0], rpy: [0, 0, 0]}
      axis: [0, 0, -1]
      limits: {lower: -0.1, upper: 1.22, velocity: 1, effort: 10}
      mimic: {joint: motor_finger3, expression: "-0.06965*x^5 + 0.4258*x^4 + -0.7659*x^3 +0.3528*x^2 + 0.4078*x + 0.007414"}
    - name: LFP3_3__LFP3_3_tip
      type: fixed
      parent: LFP3_3
      child: LFP3_3_tip
      origin: {xyz: [0.0175, -0.0111, 0], rpy: [1.5708, 0, -0.13]}
    - name: LFP2_3__LFP2_3_tip
      type: fixed
      parent: LFP2_3
      child: LFP2_3_tip
      origin: {xyz: [0.0175, -0.0111, 0], rpy: [1.5708, 0, -0.13]}
    - name: LFP1_3__LFP1_3_tip
      type: fixed
      parent: LFP1_3
      child: LFP1_3_tip
      origin: {xyz: [0.0175, -0.0111, 0], rpy: [1.5708, 0, -0.13]}
    - name: SFP1_2__SFP1_2_tip
      type: fixed
      parent: SFP1_2
      child: SFP1_2_tip
      origin: {xyz: [0.0175, -0.0111, 0], rpy: [1.5708, 0, -0.13]}
fingers:
  - {name: finger_1, tip: LFP1_3, contact: {link: LFP1_3_tip}}
  - {name: finger_2, tip: LFP2_3, contact: {link: LFP2_3_tip}}
  - {name: finger_3, tip: LFP3_3, contact: {link: LFP3_3_tip}}
  - {name: thumb, tip: SFP1_2, contact: {link: SFP1_2_tip}}
opposing_finger: thumb
defaults:
  friction: 0.5            # rubber on stainless 316
  torsion_friction: 0.002  # m, soft-finger torsional coefficient of the rubber pads (estimate)
  stiffness: 1.981511      # N·m per rad of motor position error
  torque_limit: 3.3        # N·m continuous (≈ 636 mA, ≈ 1.67 rad of error)
  torque_peak: 5.3         # N·m peak (≈ 1021 mA)
  max_current_ma: 636
actuators:
  - {name: motor_finger1}
  - {name: motor_finger2}
  - {name: motor_finger3}
  - {name: motor_thumb}
motor_constants:
  K_t: 0.0418         # N·m/A
  R_M: 2.62           # ohm
  gear: 138
  efficiency: 0.9
  K_p: 1.0            # V/rad, fixed in the firmware
  pulley_radius: 0.008  # m
