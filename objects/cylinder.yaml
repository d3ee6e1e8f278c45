# A can lying across the fingers: radius 3 cm, length 9 cm, its axis along the palm x axis
# (the superquadric's z axis turned by pitch 90°, URDF roll-pitch-yaw). ε1 = 0.1 flattens the ends,
# ε2 = 1 keeps the cross-section round. All four fingertips reach it (ε ≈ 0.16 at their first contacts).
name: cylinder
superquadric:
  size: [3.0, 3.0, 4.5]
  exponents: [0.1, 1.0]
  unit: cm
pose:
  position: [0.0, 0.0, 0.22]
  unit: m
  rotation: {euler: [0.0, 90.0, 0.0], unit: deg, convention: rpy}
mass: 0.2
