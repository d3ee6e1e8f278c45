# A 8 x 5 x 5 cm block (ε = 0.1: nearly sharp edges), long side along the palm x axis so that the
# two outer fingers and the thumb all meet a face. All four fingertips reach it and no other
# link touches it at the pre-grasp; the plan holds in simulation (1.2 mm, 4.5° under gravity).
name: box
superquadric:
  size: [4.0, 2.5, 2.5]
  exponents: [0.1, 0.1]
  unit: cm
pose:
  position: [0.0, -0.015, 0.225]
  unit: m
  rotation: {euler: [0.0, 0.0, 0.0], unit: deg, convention: zyz}
mass: 0.1
