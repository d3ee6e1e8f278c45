"""The superquadric object model (paper eqs. 8, 9): inside-outside function, radial distance,
outward normals, surface points, volume and support, all batched and overflow-safe.

Conventions (planner.md §1): lengths in metres; `rotation` maps object-frame vectors into the palm
frame, so a palm point p has object coordinates `R.T @ (p - position)`. Every evaluation works in
the log domain, so exponents as small as 0.01 and points far from the object neither overflow nor
produce NaN for negative coordinates (the absolute values the paper's eq. 9 omits).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from eegrasp.arrays import norms

_TINY = 1e-300  # floor on |x|/a, |y|/a, |z|/a before taking logs (coordinate planes)


def spow(c: np.ndarray, e: float) -> np.ndarray:
    """Signed power sign(c)·|c|^e, the form eq. 8 needs for negative cosines and sines."""
    c = np.asarray(c, dtype=float)
    return np.sign(c) * np.abs(c) ** e


def _frozen(a: ArrayLike, shape: tuple[int, ...], name: str) -> np.ndarray:
    """Copy `a` to a read-only float array of the given shape (a frozen dataclass field)."""
    arr = np.array(a, dtype=float).reshape(shape) if np.size(a) == int(np.prod(shape)) else None
    if arr is None:
        raise ValueError(f"superquadric {name} must have shape {shape}, got {np.shape(a)}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class Superquadric:
    """A superquadric solid: semi-axes `a` (m), exponents `eps` = (ε1, ε2), pose in the palm frame."""

    a: np.ndarray
    eps: np.ndarray
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    name: str = "object"

    def __post_init__(self) -> None:
        """Validate shapes and values and freeze the arrays (callers cannot mutate a shared object)."""
        a = _frozen(self.a, (3,), "a")
        eps = _frozen(self.eps, (2,), "eps")
        pos = _frozen(self.position, (3,), "position")
        rot = _frozen(self.rotation, (3, 3), "rotation")
        if not (np.all(np.isfinite(a)) and np.all(a > 0)):
            raise ValueError(f"superquadric semi-axes must be finite and > 0, got {a.tolist()}")
        if not (np.all(np.isfinite(eps)) and np.all(eps > 0)):
            raise ValueError(f"superquadric exponents must be finite and > 0, got {eps.tolist()}")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(rot))):
            raise ValueError("superquadric pose must be finite")
        if not (np.allclose(rot.T @ rot, np.eye(3), atol=1e-6) and np.linalg.det(rot) > 0):
            raise ValueError("superquadric rotation must be a proper rotation matrix")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "eps", eps)
        object.__setattr__(self, "position", pos)
        object.__setattr__(self, "rotation", rot)

    # ------------------------------------------------------------------ frames
    @property
    def center(self) -> np.ndarray:
        """The object centre in the palm frame (the origin of the object frame)."""
        return self.position

    def to_object(self, p_palm: np.ndarray) -> np.ndarray:
        """Palm-frame points (N,3) → object-frame coordinates (N,3)."""
        p = np.atleast_2d(np.asarray(p_palm, dtype=float))
        return (p - self.position) @ self.rotation

    def to_palm(self, p_obj: np.ndarray) -> np.ndarray:
        """Object-frame points (N,3) → palm-frame points (N,3)."""
        p = np.atleast_2d(np.asarray(p_obj, dtype=float))
        return p @ self.rotation.T + self.position

    def with_pose(self, position: np.ndarray, rotation: np.ndarray) -> Superquadric:
        """The same shape at another pose (used by `--pose` overrides and pose searches)."""
        return Superquadric(self.a, self.eps, position, rotation, self.name)

    # ------------------------------------------------------- inside-outside
    def _log_terms(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Logs of |x|/a1, |y|/a2, |z|/a3 (floored) and log F, for object-frame points q (N,3)."""
        e1, e2 = self.eps
        with np.errstate(divide="ignore"):
            lr = np.log(np.maximum(np.abs(q) / self.a, _TINY))
        ls = np.logaddexp(2.0 / e2 * lr[:, 0], 2.0 / e2 * lr[:, 1])  # log S, S = X + Y
        logF = np.logaddexp(e2 / e1 * ls, 2.0 / e1 * lr[:, 2])
        return lr[:, 0], lr[:, 1], lr[:, 2], logF

    def log_inside_outside(self, p_palm: np.ndarray) -> np.ndarray:
        """log F for palm points (N,): never overflows, −690 or so at the centre."""
        return self._log_terms(self.to_object(p_palm))[3]

    def inside_outside(self, p_palm: np.ndarray) -> np.ndarray:
        """Eq. 9 with absolute values: F < 1 inside, 1 on the surface, > 1 outside (inf if it overflows)."""
        with np.errstate(over="ignore"):
            return np.exp(self.log_inside_outside(p_palm))

    def radial_distance(self, p_palm: np.ndarray) -> np.ndarray:
        """Radial Euclidean distance |p|(1 − F^(−ε1/2)) from the surface along the ray through the centre.

        Negative inside, exact for ellipsoids along that ray, an overestimate of the true Euclidean
        distance elsewhere (measured on the paper's object 01: up to 22 % at 5 mm outside, 25 % at
        1 mm). F^(ε1/2) is homogeneous of degree 1, so this is |p| minus the centre-to-surface length
        along p's ray. At the centre itself the ray is undefined and −min(a) (the exact depth for an
        ellipsoid) is returned.
        """
        q = self.to_object(p_palm)
        r = norms(q, axis=1)
        logF = self._log_terms(q)[3]
        with np.errstate(over="ignore"):
            d = r * (1.0 - np.exp(-0.5 * self.eps[0] * logF))
        centre = r <= 1e-12 * float(self.a.min())
        d = np.where(centre, -float(self.a.min()), d)
        return d

    def on_surface(self, p_palm: np.ndarray, gap: float, tol: float = 1e-9) -> np.ndarray:
        """The paper's band between the surface and a virtual inner superquadric: −gap−tol ≤ d ≤ tol."""
        d = self.radial_distance(p_palm)
        return (d >= -gap - tol) & (d <= tol)

    # --------------------------------------------------------------- normals
    def normals_object(self, q: np.ndarray) -> np.ndarray:
        """Unit outward normals ∇F/|∇F| at object-frame points q (N,3), computed in the log domain.

        ∇F is homogeneous, so its direction is constant along rays through the centre and only log
        ratios matter: components are exp of log-magnitudes minus their maximum, signed by the
        coordinates. Coordinates on a coordinate plane are floored (1e-300 of the semi-axis), which
        gives the correct limit wherever the exponent of that coordinate is positive (ε < 2): at the
        poles of the paper's object 01, where ∇F itself is NaN, the normal comes out as ±e_z. The
        centre (no ray) returns +e_z of the object frame.
        """
        q = np.atleast_2d(np.asarray(q, dtype=float))
        e1, e2 = self.eps
        lx, ly, lz, _ = self._log_terms(q)
        ls = np.logaddexp(2.0 / e2 * lx, 2.0 / e2 * ly)
        common = np.log(2.0 / e1) + (e2 / e1 - 1.0) * ls
        lg = np.stack(
            [
                common + (2.0 / e2 - 1.0) * lx - np.log(self.a[0]),
                common + (2.0 / e2 - 1.0) * ly - np.log(self.a[1]),
                np.full_like(lz, np.log(2.0 / e1)) + (2.0 / e1 - 1.0) * lz - np.log(self.a[2]),
            ],
            axis=1,
        )
        # On a coordinate plane the component is exactly 0 when its exponent 2/ε − 1 is ≥ 0 (ε ≤ 2);
        # for a non-convex exponent (ε > 2) the derivative is infinite there: the floor makes it
        # dominate, with + chosen at the cusp.
        expo = np.array([2.0 / e2 - 1.0, 2.0 / e2 - 1.0, 2.0 / e1 - 1.0])
        sgn = np.where(q > 0, 1.0, np.where(q < 0, -1.0, np.where(expo < 0, 1.0, 0.0)))
        g = sgn * np.exp(lg - lg.max(axis=1, keepdims=True))
        nrm = norms(g, axis=1, keepdims=True)
        centre = (norms(q, axis=1) <= 1e-12 * float(self.a.min())) | (nrm[:, 0] == 0)
        g = np.where(centre[:, None], np.array([0.0, 0.0, 1.0]), g / np.where(nrm == 0, 1.0, nrm))
        return g

    def normals(self, p_palm: np.ndarray) -> np.ndarray:
        """Unit OUTWARD normals (N,3) in the palm frame at palm points (friction cones use the negative)."""
        return self.normals_object(self.to_object(p_palm)) @ self.rotation.T

    # ---------------------------------------------------------- parametric
    def surface_object(self, eta: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Eq. 8 in the object frame with signed powers; eta ∈ [−π/2, π/2], omega ∈ [−π, π] broadcast."""
        eta, omega = np.broadcast_arrays(np.asarray(eta, dtype=float), np.asarray(omega, dtype=float))
        e1, e2 = self.eps
        ce, se = spow(np.cos(eta), e1), spow(np.sin(eta), e1)
        x = self.a[0] * ce * spow(np.cos(omega), e2)
        y = self.a[1] * ce * spow(np.sin(omega), e2)
        z = self.a[2] * se
        return np.stack([x, y, z], axis=-1).reshape(-1, 3)

    def surface(self, eta: np.ndarray, omega: np.ndarray) -> np.ndarray:
        """Eq. 8 surface points (N,3) in the palm frame for broadcast parameter arrays eta, omega."""
        return self.to_palm(self.surface_object(eta, omega))

    def surface_grid(self, n_eta: int = 32, n_omega: int = 64) -> np.ndarray:
        """A deterministic grid of surface points in the palm frame (poles included once each)."""
        eta = np.linspace(-np.pi / 2, np.pi / 2, n_eta)
        omega = np.linspace(-np.pi, np.pi, n_omega, endpoint=False)
        E, O = np.meshgrid(eta[1:-1], omega, indexing="ij")
        pts = self.surface_object(E.ravel(), O.ravel())
        poles = np.array([[0.0, 0.0, -self.a[2]], [0.0, 0.0, self.a[2]]])
        return self.to_palm(np.vstack([poles[:1], pts, poles[1:]]))

    # ----------------------------------------------------------- integrals
    def volume(self) -> float:
        """Closed-form volume 2·a1a2a3·ε1ε2·B(ε1/2 + 1, ε1)·B(ε2/2, ε2/2) (Jaklič et al.), in m³."""
        from scipy.special import beta  # lazy: scipy.special costs ~40 ms of every command's start-up

        e1, e2 = (float(v) for v in self.eps)
        return float(2.0 * np.prod(self.a) * e1 * e2 * beta(e1 / 2 + 1, e1) * beta(e2 / 2, e2 / 2))

    def support(self, u_palm: np.ndarray) -> np.ndarray:
        """Support function h(u) = max over the solid of u·(x − centre) for palm directions u (N,3).

        The solid is the unit ball of the nested norm ‖(‖(x/a1, y/a2)‖_p, z/a3)‖_q with p = 2/ε2,
        q = 2/ε1, so for ε ≤ 2 (convex) h is the nested dual norm with p* = p/(p−1), q* = q/(q−1),
        exact. For a non-convex exponent (> 2) h is taken over a dense parametric grid.
        """
        u = np.atleast_2d(np.asarray(u_palm, dtype=float)) @ self.rotation  # object-frame directions
        e1, e2 = (float(v) for v in self.eps)
        if e1 > 2.0 or e2 > 2.0:
            pts = _grid_hull(self)
            return np.concatenate([(u[k:k + _ROWS] @ pts.T).max(axis=1) for k in range(0, len(u), _ROWS)])
        au = np.abs(u) * self.a
        ps = 1.0 / (1.0 - e2 / 2.0) if e2 < 2.0 else np.inf  # p* for p = 2/ε2
        qs = 1.0 / (1.0 - e1 / 2.0) if e1 < 2.0 else np.inf
        inner = _pnorm(au[:, 0], au[:, 1], ps)
        return _pnorm(inner, au[:, 2], qs)

    def support_point_object(self, u_obj: np.ndarray) -> np.ndarray:
        """The surface point (N,3) whose outward normal is u (object frame): the argmax of u·x.

        Closed form for ε1, ε2 < 2 (strictly convex, smooth): with v = (a1u1, a2u2, a3u3), the
        normal ∝ (C^(2−ε1)c^(2−ε2)/a1, C^(2−ε1)s^(2−ε2)/a2, S^(2−ε1)/a3) of eq. 8 inverts to
        c, s = spow(v1/ρ, 1/(2−ε2)), spow(v2/ρ, …), ρ = ‖(v1, v2)‖_(2/(2−ε2)), and C, S likewise
        from (ρ, v3). Every ratio is ≤ 1 in magnitude, so no power overflows. For ε ≥ 2 the
        support point of a dense parametric grid is returned.
        """
        u = np.atleast_2d(np.asarray(u_obj, dtype=float))
        e1, e2 = (float(v) for v in self.eps)
        if e1 >= 2.0 or e2 >= 2.0:
            pts = _grid_hull(self)
            return pts[np.concatenate([np.argmax(u[k:k + _ROWS] @ pts.T, axis=1) for k in range(0, len(u), _ROWS)])]
        v = u * self.a
        p2, p1 = 2.0 - e2, 2.0 - e1
        rho = _pnorm(np.abs(v[:, 0]), np.abs(v[:, 1]), 2.0 / p2)
        sig = _pnorm(rho, np.abs(v[:, 2]), 2.0 / p1)
        rs = np.where(rho > 0, rho, 1.0)
        ss = np.where(sig > 0, sig, 1.0)
        cw = np.where(rho > 0, np.abs(v[:, 0]) / rs, 1.0)  # |c_ω|^(2−ε2) and |s_ω|^(2−ε2)
        sw = np.where(rho > 0, np.abs(v[:, 1]) / rs, 0.0)
        ce = (rho / ss) ** (e1 / p1)  # C^ε1
        se = (np.abs(v[:, 2]) / ss) ** (e1 / p1)
        x = self.a[0] * ce * np.sign(v[:, 0]) * cw ** (e2 / p2)
        y = self.a[1] * ce * np.sign(v[:, 1]) * sw ** (e2 / p2)
        z = self.a[2] * np.sign(v[:, 2]) * se
        return np.stack([x, y, z], axis=1)

    def support_point(self, u_palm: np.ndarray) -> np.ndarray:
        """Palm-frame surface points (N,3) maximising u·x over the solid, for palm directions u (N,3)."""
        return self.to_palm(self.support_point_object(np.atleast_2d(np.asarray(u_palm, float)) @ self.rotation))

    def radial_projection(self, p_palm: np.ndarray) -> np.ndarray:
        """The surface point on the ray from the centre through each palm point (N,3)."""
        q = self.to_object(p_palm)
        logF = self._log_terms(q)[3]
        scale = np.exp(-0.5 * float(self.eps[0]) * logF)  # 1/G, G = F^(ε1/2) homogeneous of degree 1
        return self.to_palm(q * scale[:, None])

    def lowest_z(self) -> float:
        """The lowest palm-frame z of the solid (used to reject poses that cut the palm plane z = 0)."""
        return float(self.position[2] - self.support(np.array([[0.0, 0.0, -1.0]]))[0])

    @property
    def max_semi_axis(self) -> float:
        """The largest semi-axis: the default characteristic length ρ of the wrench space."""
        return float(self.a.max())

    def __repr__(self) -> str:
        """Readable one-line form with rounded numbers."""
        return (
            f"Superquadric(name={self.name!r}, a={np.round(self.a, 6).tolist()}, "
            f"eps={np.round(self.eps, 6).tolist()}, position={np.round(self.position, 6).tolist()})"
        )


_ROWS = 256  # directions per product against the grid hull: bounded memory (was N × 65,341 in one go: 7.4 GB)
_HULLS: dict[tuple[float, ...], np.ndarray] = {}


def _grid_hull(sq: Superquadric) -> np.ndarray:
    """The vertices (object frame, in grid order) of the convex hull of a dense parametric grid of the
    surface (181 × 361): where every linear function's max over the grid lies, so the support of a
    non-convex superquadric (ε ≥ 2) is exact over the grid at a fraction of its points. Per shape, once."""
    key = (*map(float, sq.a), *map(float, sq.eps))
    hit = _HULLS.get(key)
    if hit is not None:
        return hit
    from scipy.spatial import ConvexHull  # lazy: only non-convex exponents come here

    pts = sq.surface_object(*np.meshgrid(np.linspace(-np.pi / 2, np.pi / 2, 181),
                                         np.linspace(-np.pi, np.pi, 361), indexing="ij"))
    hull = pts[np.unique(ConvexHull(pts).vertices)]
    if len(_HULLS) >= 16:
        _HULLS.clear()
    _HULLS[key] = hull
    return hull


def _pnorm(x: np.ndarray, y: np.ndarray, p: float) -> np.ndarray:
    """‖(x, y)‖_p for non-negative arrays, stable for large p (p = inf allowed)."""
    m = np.maximum(x, y)
    if np.isinf(p):
        return m
    safe = np.where(m > 0, m, 1.0)
    return np.where(m > 0, safe * ((x / safe) ** p + (y / safe) ** p) ** (1.0 / p), 0.0)
