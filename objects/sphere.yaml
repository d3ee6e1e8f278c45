# A 7 cm ball in front of HERI II's fingertips (palm frame = the URDF root `world`).
# All four fingertips reach it on their first crossing; with those contacts (μ = 0.5, 8 cone edges,
# ρ = 35 mm) the grasp is in force closure with ε ≈ 0.24.
name: sphere
superquadric:
  size: [35, 35, 35]
  exponents: [1.0, 1.0]
  unit: mm
pose:
  position: [0.0, 0.0, 0.225]
  unit: m
mass: 0.15
