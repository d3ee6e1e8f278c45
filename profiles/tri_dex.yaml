# tri_dex: a three-finger dexterous hand of our own design to exercise multi-actuator fingers.
# Two fingers (index, middle) and an opposing thumb; every finger has an actuated abduction
# joint (about y) and actuated proximal and middle flexion (about x); the distal joint follows
# the middle one through a linear coupling (0.8). Fingers stand on +z, curl towards +y; the
# thumb stands opposite and curls towards -y. Lengths: 40/30/25 mm phalanges, 8 mm radius.
schema: eegrasp/profile@1
name: tri_dex
description: three-finger hand, 3 actuators per finger, abduction on every finger
kinematics:
  root: palm
  links:
    - name: palm
      collision:
        - box: {size: [0.08, 0.1, 0.02]}
          origin: {xyz: [0.0, 0.0, 0.01]}
    - {name: index_base}
    - name: index_proximal
      collision: [{cylinder: {radius: 0.008, length: 0.04}, origin: {xyz: [0.0, 0.0, 0.02]}}]
    - name: index_middle
      collision: [{cylinder: {radius: 0.008, length: 0.03}, origin: {xyz: [0.0, 0.0, 0.015]}}]
    - name: index_distal
      collision:
        - {cylinder: {radius: 0.008, length: 0.017}, origin: {xyz: [0.0, 0.0, 0.0085]}}
        - {sphere: {radius: 0.008}, origin: {xyz: [0.0, 0.0, 0.017]}}
    - {name: middle_base}
    - name: middle_proximal
      collision: [{cylinder: {radius: 0.008, length: 0.04}, origin: {xyz: [0.0, 0.0, 0.02]}}]
    - name: middle_middle
      collision: [{cylinder: {radius: 0.008, length: 0.03}, origin: {xyz: [0.0, 0.0, 0.015]}}]
    - name: middle_distal
      collision:
        - {cylinder: {radius: 0.008, length: 0.017}, origin: {xyz: [0.0, 0.0, 0.0085]}}
        - {sphere: {radius: 0.008}, origin: {xyz: [0.0, 0.0, 0.017]}}
    - {name: thumb_base}
    - name: thumb_proximal
      collision: [{cylinder: {radius: 0.008, length: 0.04}, origin: {xyz: [0.0, 0.0, 0.02]}}]
    - name: thumb_middle
      collision: [{cylinder: {radius: 0.008, length: 0.03}, origin: {xyz: [0.0, 0.0, 0.015]}}]
    - name: thumb_distal
      collision:
        - {cylinder: {radius: 0.008, length: 0.017}, origin: {xyz: [0.0, 0.0, 0.0085]}}
        - {sphere: {radius: 0.008}, origin: {xyz: [0.0, 0.0, 0.017]}}
  joints:
    # index finger
    - {name: index_abd, type: revolute, parent: palm, child: index_base, origin: {xyz: [-0.022, -0.035, 0.02]},
       axis: [0.0, 1.0, 0.0], limits: {lower: -0.3, upper: 0.3, velocity: 2.0, effort: 1.0}}
    - {name: index_mcp, type: revolute, parent: index_base, child: index_proximal, axis: [-1.0, 0.0, 0.0],
       limits: {lower: 0.0, upper: 1.4, velocity: 2.0, effort: 1.0}}
    - {name: index_pip, type: revolute, parent: index_proximal, child: index_middle, origin: {xyz: [0.0, 0.0, 0.04]},
       axis: [-1.0, 0.0, 0.0], limits: {lower: 0.0, upper: 1.5, velocity: 2.0, effort: 1.0}}
    - {name: index_dip, type: revolute, parent: index_middle, child: index_distal, origin: {xyz: [0.0, 0.0, 0.03]},
       axis: [-1.0, 0.0, 0.0], limits: {lower: 0.0, upper: 1.3, velocity: 2.0, effort: 1.0},
       mimic: {joint: index_pip, multiplier: 0.8}}
    # middle finger
    - {name: middle_abd, type: revolute, parent: palm, child: middle_base, origin: {xyz: [0.022, -0.035, 0.02]},
       axis: [0.0, 1.0, 0.0], limits: {lower: -0.3, upper: 0.3, velocity: 2.0, effort: 1.0}}
    - {name: middle_mcp, type: revolute, parent: middle_base, child: middle_proximal, axis: [-1.0, 0.0, 0.0],
       limits: {lower: 0.0, upper: 1.4, velocity: 2.0, effort: 1.0}}
    - {name: middle_pip, type: revolute, parent: middle_proximal, child: middle_middle, origin: {xyz: [0.0, 0.0, 0.04]},
       axis: [-1.0, 0.0, 0.0], limits: {lower: 0.0, upper: 1.5, velocity: 2.0, effort: 1.0}}
    - {name: middle_dip, type: revolute, parent: middle_middle, child: middle_distal, origin: {xyz: [0.0, 0.0, 0.03]},
       axis: [-1.0, 0.0, 0.0], limits: {lower: 0.0, upper: 1.3, velocity: 2.0, effort: 1.0},
       mimic: {joint: middle_pip, multiplier: 0.8}}
    # thumb
    - {name: thumb_abd, type: revolute, parent: palm, child: thumb_base, origin: {xyz: [0.0, 0.035, 0.02]},
       axis: [0.0, 1.0, 0.0], limits: {lower: -0.5, upper: 0.5, velocity: 2.0, effort: 1.0}}
    - {name: thumb_mcp, type: revolute, parent: thumb_base, child: thumb_proximal, axis: [1.0, 0.0, 0.0],
       limits: {lower: 0.0, upper: 1.4, velocity: 2.0, effort: 1.0}}
    - {name: thumb_pip, type: revolute, parent: thumb_proximal, child: thumb_middle, origin: {xyz: [0.0, 0.0, 0.04]},
       axis: [1.0, 0.0, 0.0], limits: {lower: 0.0, upper: 1.5, velocity: 2.0, effort: 1.0}}
    - {name: thumb_dip, type: revolute, parent: thumb_middle, child: thumb_distal, origin: {xyz: [0.0, 0.0, 0.03]},
       axis: [1.0, 0.0, 0.0], limits: {lower: 0.0, upper: 1.3, velocity: 2.0, effort: 1.0},
       mimic: {joint: thumb_pip, multiplier: 0.8}}
fingers:
  # planning point: on the pad of the distal phalanx, 6 mm off its axis towards the palm centre
  - {name: index, tip: index_distal, contact: {link: index_distal, offset: [0.0, 0.006, 0.017]}}
  - {name: middle, tip: middle_distal, contact: {link: middle_distal, offset: [0.0, 0.006, 0.017]}}
  - {name: thumb, tip: thumb_distal, contact: {link: thumb_distal, offset: [0.0, -0.006, 0.017]}}
opposing_finger: thumb
defaults:
  friction: 0.6
  torsion_friction: 0.002
  force_limit: 15.0
  stiffness: 0.8       # N·m/rad
  torque_limit: 0.6    # N·m
  torque_peak: 1.0
actuators:
  - {name: index_abd}
  - {name: index_mcp}
  - {name: index_pip}
  - {name: middle_abd}
  - {name: middle_mcp}
  - {name: middle_pip}
  - {name: thumb_abd}
  - {name: thumb_mcp}
  - {name: thumb_pip}
