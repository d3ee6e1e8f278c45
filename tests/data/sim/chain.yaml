# Coupling chains for the simulator tests: b mimics a linearly, c mimics b linearly, d mimics b
# through an expression; every coupling composes to a known polynomial of the actuated joint a.
schema: eegrasp/profile@1
name: chain
kinematics:
  root: base
  links:
    - name: base
    - name: l1
      collision:
      - box: {size: [0.04, 0.01, 0.01]}
        origin: {xyz: [0.02, 0, 0]}
    - name: l2
      collision:
      - box: {size: [0.04, 0.01, 0.01]}
        origin: {xyz: [0.02, 0, 0]}
    - name: l3
      collision:
      - sphere: {radius: 0.006}
    - name: l4
      collision:
      - cylinder: {radius: 0.004, length: 0.02}
  joints:
    - {name: a, type: revolute, parent: base, child: l1, axis: [0, 0, 1], limits: {lower: 0.0, upper: 1.0}}
    - {name: b, type: revolute, parent: l1, child: l2, origin: {xyz: [0.04, 0, 0]}, axis: [0, 0, 1],
       limits: {lower: -3, upper: 3}, mimic: {joint: a, multiplier: 2.0, offset: 0.1}}
    - {name: c, type: revolute, parent: l2, child: l3, origin: {xyz: [0.04, 0, 0]}, axis: [0, 0, 1],
       limits: {lower: -3, upper: 3}, mimic: {joint: b, multiplier: -0.5, offset: 0.0}}
    - {name: d, type: revolute, parent: l3, child: l4, origin: {xyz: [0.01, 0, 0]}, axis: [0, 1, 0],
       limits: {lower: -5, upper: 5}, mimic: {joint: b, expression: "x^2"}}
fingers:
  - {name: f, tip: l4}
defaults:
  stiffness: 0.5
