# The paper's object 02 (Section VII, Fig. 7): Λ = [2.89, 3.0, 4.825, 1.0, 1.0] (cm, an ellipsoid),
# pose [0.0, 0.0, 0.223] m, [0, -90, 0] deg in the palm frame (HERI II URDF root `world`).
# ZYZ Euler angles (rpy gives the same matrix here). The mass is not in the paper: 0.1 kg is assumed.
name: object02
superquadric:
  size: [2.89, 3.0, 4.825]
  exponents: [1.0, 1.0]
  unit: cm
pose:
  position: [0.0, 0.0, 0.223]
  unit: m
  rotation: {euler: [0.0, -90.0, 0.0], unit: deg, convention: zyz}
mass: 0.1
