# objects/sphere.yaml (a 7 cm ball, 150 g) moved into the reach of the Allegro right hand as its maker
# ships it (dex allegro_hand_right.urdf, palm frame = the URDF root base_link; the palm faces +x,
# the fingers stand on +z). Planned on the plain URDF (fingers inferred, hand data estimated): index,
# middle and thumb in force closure (ε ≈ 0.15), no link inside the ball at the pre-grasp; held in
# `eegrasp simulate` (tests/test_hand_dex.py).
name: sphere_allegro
superquadric:
  size: [35, 35, 35]
  exponents: [1.0, 1.0]
  unit: mm
pose:
  position: [0.08, 0.0, 0.05]
  unit: m
mass: 0.15
