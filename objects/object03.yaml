# The paper's object 03 (Section VII, Fig. 7), in the paper's own compact form
# Λ = [a1, a2, a3, e1, e2, px, py, pz, phi, theta, psi]: a box-like superquadric (ε = 0.1).
# Sizes in cm, position in m, angles in degrees, ZYZ. The mass is not in the paper: 0.05 kg is assumed.
name: object03
lambda: [1.75, 2.25, 3.0, 0.1, 0.1, 0.0, 0.0, 0.22, 0.0, 0.0, 0.0]
lambda_units: {size: cm, position: m, angles: deg}
lambda_convention: zyz
mass: 0.05
