# objects/sphere.yaml (a 7 cm ball, 150 g) above the palm of the Barrett BH8 as its maker ships it
# (dex bhand_model.urdf, palm frame = base_link, fingers curl towards +z). Planned on the plain URDF
# (fingers inferred, hand data estimated): all three fingers in force closure (ε ≈ 0.16); the
# medial links are reported inside the ball at the pre-grasp, yet the grasp holds in
# `eegrasp simulate` (tests/test_hand_dex.py).
name: sphere_barrett
superquadric:
  size: [35, 35, 35]
  exponents: [1.0, 1.0]
  unit: mm
pose:
  position: [0.0, 0.0, 0.12]
  unit: m
mass: 0.15
