"""Objects from points: cloud and mesh readers, outlier-aware superquadric recovery, clustering.

`eegrasp fit` reads a cloud or a mesh (`readers`, `cloud`), recovers a superquadric (`ems`, on the
radial distance and its exact Jacobian in `radial`), rates the fit (`quality`) and writes an object
YAML the object reader reads unchanged (`document`). `cluster` splits a scene on a support plane.
Nothing here knows about hands.
"""

from __future__ import annotations

import numpy as np

from eegrasp.fit.ems import FitSettings, Recovery, recover
from eegrasp.fit.quality import FitQuality, assess

__all__ = ["FitQuality", "FitSettings", "Recovery", "assess", "fit_points", "recover"]


def fit_points(
    points: np.ndarray, settings: FitSettings | None = None, extra_warnings: tuple[str, ...] = ()
) -> tuple[Recovery, FitQuality]:
    """Recover a superquadric from validated points (N,3) and rate it."""
    settings = settings or FitSettings()
    rec = recover(points, settings)
    return rec, assess(rec, np.asarray(points, dtype=float), settings.seed, extra_warnings)
