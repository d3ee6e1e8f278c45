"""One candidate pose through the real planner, and the same grasp under pose perturbations.

Everything here is a pure function of (context, candidate number, pose), so a worker process
computes exactly what the parent would: the order of evaluation never changes a result.

Outcome categories (the summary's rejection reasons): `collision` (a link other than the contact
fingertips lies deeper than the surface gap at the pre-grasp: the planner's penetrating links),
`opposing_finger_misses`, `fewer_than_2_contacts`, `no_admissible_forces`, `not_in_force_closure`,
or `force_closure` (a grasp).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from eegrasp import rotations
from eegrasp.objects.superquadric import Superquadric
from eegrasp.planner.pipeline import Planner, PlanResult, PrimitiveColumn
from eegrasp.search.candidates import Candidates
from eegrasp.search.handcache import HandCache
from eegrasp.search.screen import PASS, SCREEN_REASONS, Screen, screen

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand

GRASP = "force_closure"
PLAN_REASONS = ("collision", "opposing_finger_misses", "fewer_than_2_contacts", "no_admissible_forces",
                "not_in_force_closure")


@dataclass(frozen=True, eq=False)
class Context:
    """What every evaluation needs: the hand, its primitives and cache, the object, the planner."""

    hand: Hand
    columns: tuple[PrimitiveColumn, ...]
    cache: HandCache
    shape: Superquadric  # the object at the identity pose (object frame)
    name: str
    wrench_object: np.ndarray  # (6,) the load in the object frame (gravity moves with the object)
    planner: Planner

    def wrench(self, R: np.ndarray) -> np.ndarray:
        """The load in the palm frame for an object → palm rotation R."""
        w = self.wrench_object
        return np.concatenate([R @ w[:3], R @ w[3:]])


def screen_block(ctx: Context, cand: Candidates) -> Screen:
    """The screen with the planner's contact model: pad (first touch of any solid, whole-hand clearance)
    or the planning frame (fingertip points, penetration beyond the gap)."""
    s = ctx.planner.settings
    return screen(ctx.cache, ctx.shape, cand, s.gap, pad=s.pad, clearance=s.clearance)


def category(result: PlanResult) -> str:
    """The outcome category of a plan (see the module docstring)."""
    if result.penetrating:
        return "collision"
    if result.status == "ok":
        return GRASP if result.holds else "not_in_force_closure"
    why = result.reason or ""
    if "the opposing finger" in why:
        return "opposing_finger_misses"
    if "inside the object at the pre-grasp" in why:  # the pad model's whole-hand clearance rule
        return "collision"
    if "a grasp needs two contact regions" in why:
        return "fewer_than_2_contacts"
    if "not in force closure" in why:
        return "not_in_force_closure"
    return "no_admissible_forces"


def plan_at(ctx: Context, R: np.ndarray, p: np.ndarray) -> PlanResult:
    """The planner's answer for the object at pose (R, p) in the palm frame."""
    sq = Superquadric(ctx.shape.a, ctx.shape.eps, p, R, ctx.name)
    return ctx.planner.plan(ctx.hand, sq, ctx.wrench(R), ctx.columns)


def plan_many(ctx: Context, index: np.ndarray, R: np.ndarray, p: np.ndarray
              ) -> list[tuple[int, str, PlanResult | None]]:
    """(candidate, category, PlanResult for grasps else None) for each pose, in the given order."""
    out: list[tuple[int, str, PlanResult | None]] = []
    for i, Ri, pi in zip(index, R, p, strict=True):
        res = plan_at(ctx, Ri, pi)
        cat = category(res)
        out.append((int(i), cat, res if cat == GRASP else None))
    return out


@dataclass(frozen=True)
class Robust:
    """A grasp's quality under K pose perturbations (Dex-Net 2.0's robust metric, our variant)."""

    k: int
    fc_probability: float  # fraction of the K perturbed poses still giving a force-closure grasp
    epsilon_q25: float  # 25th percentile (lower) of ε over the K poses, 0 where no grasp
    epsilon_min: float
    epsilon_mean: float
    disturbance: float = 1.0  # fraction of push directions the nominal grip resists (search/disturb.py)


def perturbations(seed: int, candidate: int, k: int, noise: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """K pose errors for one candidate: rotations (K, 3, 3) and translations (K, 3) (seeded by both)."""
    rng = np.random.default_rng([seed, 0x20B, candidate])
    t = rng.normal(0.0, noise[0], size=(k, 3))
    axes = rng.normal(size=(k, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    ang = rng.normal(0.0, noise[1], size=k)
    return rotations.axis_angle(axes, ang), t


def robust_many(ctx: Context, seed: int, k: int, noise: tuple[float, float], index: np.ndarray,
                R: np.ndarray, p: np.ndarray) -> list[tuple[int, Robust]]:
    """Re-plan each grasp at K perturbed poses (rotation about the object centre, then a shift).

    Perturbed poses go through the screen first; those it rejects count as failures without a plan.
    """
    out = []
    for i, Ri, pi in zip(index, R, p, strict=True):
        dR, dt = perturbations(seed, int(i), k, noise)
        Rk = dR @ Ri
        pk = pi + dt
        cand = Candidates(np.arange(k), Rk, pk, np.arange(k), np.full(k, np.nan))
        code = screen_block(ctx, cand).code
        eps = np.zeros(k)
        for j in np.flatnonzero(code == PASS):
            res = plan_at(ctx, Rk[j], pk[j])
            if category(res) == GRASP:
                eps[j] = res.margin
        out.append((int(i), summarise(eps)))
    return out


def summarise(eps: np.ndarray) -> Robust:
    """The robust figures of K perturbed margins (0 = no force-closure grasp there)."""
    k = len(eps)
    if k == 0:  # no perturbations: the same neutral figures for every grasp (printed as null)
        return Robust(0, 0.0, 0.0, 0.0, 0.0)
    return Robust(k, float(np.count_nonzero(eps > 0)) / k, float(np.percentile(eps, 25, method="lower")),
                  float(eps.min()), float(eps.mean()))


SCREEN_REASON_NAMES = tuple(SCREEN_REASONS.values())
