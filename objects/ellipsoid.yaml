# An egg-like ellipsoid, 8 x 5.6 x 6 cm, given in the paper's compact form. All four fingertips reach
# it (ε ≈ 0.21 at their first contacts).
name: ellipsoid
lambda: [4.0, 2.8, 3.0, 1.0, 1.0, 0.0, 0.0, 0.22, 0.0, 0.0, 0.0]
lambda_units: {size: cm, position: m, angles: deg}
lambda_convention: zyz
mass: 0.08
