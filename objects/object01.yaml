# The paper's object 01 (Section VII, Fig. 7): Λ = [3.25, 3.75, 2.7, 1.0, 0.2] (cm),
# pose [0.01, 0.0, 0.22] m, [90, -90, 0] deg in the palm frame (HERI II URDF root `world`).
# The paper does not say its Euler convention; ZYZ (IIT superquadric-lib) is used, and for this pose
# rpy gives the same rotation matrix. The mass is not in the paper: 0.1 kg is assumed.
name: object01
superquadric:
  size: [3.25, 3.75, 2.7]
  exponents: [1.0, 0.2]
  unit: cm
pose:
  position: [0.01, 0.0, 0.22]
  unit: m
  rotation: {euler: [90.0, -90.0, 0.0], unit: deg, convention: zyz}
mass: 0.1
