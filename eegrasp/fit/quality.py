"""How good a fit is: distances of the inliers, inlier fraction, surface coverage, and warnings."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from eegrasp.fit.ems import EPS_MAX, EPS_MIN, Recovery
from eegrasp.fit.sampling import sample_superquadric
from eegrasp.objects.superquadric import Superquadric

FEW_POINTS = 200
LOW_COVERAGE = 0.6
LOW_INLIERS = 0.5


@dataclass(frozen=True)
class FitQuality:
    """The figures `eegrasp fit` prints and records (distances in metres)."""

    points: int
    rms: float  # RMS distance of the inliers to the surface (first-order Euclidean)
    p95: float  # 95th percentile of |distance| of the inliers
    inlier_fraction: float
    coverage: float  # fraction of the fitted surface with an inlier nearby
    iterations: int
    switches: int
    warnings: tuple[str, ...]


def coverage(sq: Superquadric, inliers: np.ndarray, rng: np.random.Generator) -> float:
    """Fraction of the surface (400 even samples) with an inlier within max(a tenth of the mean axis, 2 spacings)."""
    from scipy.spatial import cKDTree

    if len(inliers) < 2:
        return 0.0
    tree = cKDTree(inliers)
    nn = np.asarray(tree.query(inliers[:: max(1, len(inliers) // 500)], k=2)[0])
    spacing = float(np.median(nn[:, 1]))
    dist, _ = tree.query(sample_superquadric(sq, 400, rng, fine=False), k=1)
    return float(np.mean(dist < max(0.1 * float(np.mean(sq.a)), 2.0 * spacing)))


def assess(rec: Recovery, points: np.ndarray, seed: int = 0, extra: tuple[str, ...] = ()) -> FitQuality:
    """The quality of a recovery on its cloud, with the warnings a user should read."""
    inl = rec.inlier_prob > 0.5
    d = np.abs(rec.distance[inl]) if inl.any() else np.abs(rec.distance)
    sq = rec.superquadric
    cov = coverage(sq, points[inl], np.random.default_rng(seed))
    warns = list(extra)
    n = len(points)
    if n < FEW_POINTS:
        warns.append(f"only {n} points: the shape is poorly determined (give {FEW_POINTS} or more)")
    if cov < LOW_COVERAGE:
        warns.append(
            f"the points cover only {100 * cov:.0f} % of the fitted surface (a partial view): the hidden "
            "side is inferred from the superquadric's symmetry; check the size along the view"
        )
    for i, e in enumerate(sq.eps, start=1):
        if e <= EPS_MIN * 1.001 or e >= EPS_MAX * 0.999:
            warns.append(
                f"exponent ε{i} = {e:.3g} is at its bound [{EPS_MIN}, {EPS_MAX}]: the object may be sharper "
                "or less convex than a superquadric can be; the fit is approximate"
            )
    frac = float(inl.mean())
    if frac < LOW_INLIERS:
        warns.append(
            f"only {100 * frac:.0f} % of the points lie on the fitted surface: clutter, several objects or "
            "not a superquadric (crop the cloud or use --cluster)"
        )
    amax = float(sq.a.max())
    if amax > 1.0 or amax < 2e-3:
        warns.append(f"the largest semi-axis is {amax:.3g} m: check the input's unit (--unit m|cm|mm)")
    return FitQuality(
        n,
        float(np.sqrt(np.mean(d**2))),
        float(np.quantile(d, 0.95)),
        frac,
        cov,
        rec.iterations,
        rec.switches,
        tuple(warns),
    )
