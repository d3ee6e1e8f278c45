"""The whole hand against the object (issue #11): how deep every link's collision geometry lies
inside the superquadric at a configuration, and the planner's rule on it.

Depths use the same features as the first-touch search (planner/touch.py): box vertices and edges,
cylinder rims and side lines, sphere and mesh samples at the object's radial distance, and box faces
and cylinder caps against the object's exact support point. The radial distance overestimates a
depth (it is measured along the ray from the centre), so the verdict errs on the safe side.

The rule (`--contact-point pad`): at the pre-grasp configuration no link may lie deeper than the
clearance tolerance (default 0.5 mm). Under the stiffness model the fingers stay where they touched
during the grasp phase (the motors' extra travel becomes force, not motion), so the grasp
configuration is the pre-grasp one and the rule covers both. With the pad model a finger's own
links never penetrate (the finger stops at the first touch of any of them); what remains are links
no contact finger moves: the palm, static finger bases, and the links of fingers left open — a
violation there means the object pose is unreachable for this hand, and the answer is `no_grasp`
naming the link.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from eegrasp.planner.touch import Geometry, build_geometry, feature_values

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.objects.superquadric import Superquadric

CLEARANCE = 0.0005  # m: default tolerance of the whole-hand rule
# m: the least tolerance that lets a finger's own touching links pass (a first touch lies within
# touch.TOUCH_TOL = 1e-8 m of the surface, either side): 100 times that
MIN_CLEARANCE = 1e-6

_CACHE: dict[int, tuple[Hand, Geometry]] = {}


def hand_solids(hand: Hand) -> Geometry:
    """Features of every link with collision geometry (built once per hand)."""
    hit = _CACHE.get(id(hand))
    if hit is not None and hit[0] is hand:
        return hit[1]
    geom = build_geometry(hand, [n for n in hand.links if (hand.collision or {}).get(n)])
    _CACHE.clear()
    _CACHE[id(hand)] = (hand, geom)
    return geom


def link_depths(hand: Hand, poses: np.ndarray, sq: Superquadric) -> dict[str, float]:
    """Penetration depth (m, ≥ 0) of every link with geometry, at link poses (n_links, 4, 4)."""
    geom = hand_solids(hand)
    if geom.n_shapes == 0:
        return {}
    vals, _ = feature_values(geom, np.asarray(poses, float)[None], sq)
    depth = np.zeros(len(geom.links))
    np.maximum.at(depth, geom.shape_link, np.maximum(-vals[0], 0.0))
    return {name: float(depth[i]) for i, name in enumerate(geom.links)}


def penetrations(hand: Hand, poses: np.ndarray, sq: Superquadric, tol: float = CLEARANCE) -> list[tuple[str, float]]:
    """Links deeper than `tol` inside the object, deepest first: the candidate's collision verdict
    (empty = the whole hand is clear)."""
    deep = [(n, d) for n, d in link_depths(hand, poses, sq).items() if d > tol]
    return sorted(deep, key=lambda t: -t[1])


def clearance_reason(pen: list[tuple[str, float]], tol: float) -> str | None:
    """The one-line `no_grasp` reason for a whole-hand violation (None when clear)."""
    if not pen:
        return None
    link, depth = pen[0]
    more = f" (and {', '.join(n for n, _ in pen[1:])})" if len(pen) > 1 else ""
    return (f"link {link} is {depth * 1e3:.1f} mm inside the object at the pre-grasp configuration{more}: "
            f"no link may penetrate beyond {tol * 1e3:g} mm (the hand cannot reach this pose)")
