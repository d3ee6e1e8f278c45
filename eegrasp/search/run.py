"""`search()`: candidates → batched screen → the planner on survivors → robust ranking.

The library entry point the CLI calls. Work proceeds in fixed blocks of candidates (the budget, or
until the time limit): each block is generated, screened in numpy, and its survivors (per approach,
the deepest stand-offs that pass) are planned, in a process pool when `workers > 1`. Force-closure
grasps are ranked by their nominal ε; the best `ranked_pool(top)` (17 for any `top` ≤ 10, so a
smaller `top` prints a prefix of the default's grasps) are re-planned under K pose perturbations,
their planned grips pushed (search/disturb.py), and the final order is robust: the fraction of
pushes held, the probability of force closure, the 25th percentile of ε, the nominal ε,
then the candidate number (deterministic ties).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from eegrasp.constants import SEARCH_FRICTION_SAFETY
from eegrasp.objects.superquadric import Superquadric
from eegrasp.planner.pipeline import Planner, PlanResult, PlanSettings, PrimitiveColumn
from eegrasp.search.candidates import Candidates, Space, near_candidates, surface_candidates, with_file_pose
from eegrasp.search.disturb import disturbance_resisted
from eegrasp.search.evaluate import (
    GRASP,
    PLAN_REASONS,
    SCREEN_REASON_NAMES,
    Context,
    Robust,
    plan_many,
    robust_many,
    screen_block,
)
from eegrasp.search.handcache import build_hand_cache
from eegrasp.search.pool import Pool
from eegrasp.search.screen import SCREEN_REASONS, deepest_per_approach, planning_order, standoff_rank
from eegrasp.search.symmetry import distinct, symmetry

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.jsonio import JsonObject

ROBUST_METRIC = ("robust: first the fraction of 14 push directions (palm axes, cube diagonals) in which the "
                 "planned grip still balances the load plus a push of 25 % of it at the object centre (true "
                 "friction; contacts the object moves away from press no harder than planned), then the "
                 "fraction of K perturbed poses (object shifted N(0, sigma_mm) per axis and turned "
                 "N(0, sigma_deg) about a uniform axis through its centre) that still give a force-closure "
                 "grasp without collision, then the 25th percentile of epsilon over them (0 where none); "
                 "ties: nominal epsilon, then candidate number")
PLAN_BATCH = 4  # survivors per worker job (a grasp is recorded when its job returns)
MAX_TIME_CANDIDATES = 10_000_000  # --time: the candidate list is this long, searched until the time is up
POOL_TOP = 10  # the robust ranking weighs the pool of `--top 10` (the default) at least


def ranked_pool(top: int) -> int:
    """How many grasps (best nominal ε first) the robust stage ranks when `top` are printed: t + t//2 + 2
    for t = max(top, POOL_TOP). The same pool for every top ≤ 10, so `--top 3` prints the first three
    lines of `--top 10` (a pool cut to the printed count would rank a different, smaller set)."""
    t = max(top, POOL_TOP)
    return t + t // 2 + 2


@dataclass(frozen=True)
class SearchSettings:
    """Every knob of a search (the CLI options, SI units)."""

    plan: PlanSettings = field(default_factory=lambda: PlanSettings(friction_safety=SEARCH_FRICTION_SAFETY))
    budget: int | None = 2000  # candidate poses screened; None: until `time_limit`
    time_limit: float | None = None  # s
    top: int = 10
    seed: int = 0
    space: Space = field(default_factory=Space)
    pose_noise: tuple[float, float] = (0.002, math.radians(3.0))  # (m, rad) σ of the perturbations
    perturbations: int = 8  # K
    per_approach: int = 2  # stand-offs planned per approach
    workers: int = 1

    def __post_init__(self) -> None:
        check_search_settings(self)


def check_search_settings(s: SearchSettings) -> None:
    """Refuse (exit 2, naming the CLI option) counts and limits outside their domain; runs at construction."""
    from eegrasp.errors import InputError

    if s.budget is not None and s.budget < 1:
        raise InputError.at("--budget", None, f"{s.budget} candidates", "use at least 1 (default 2000)")
    if s.time_limit is not None and not (math.isfinite(s.time_limit) and s.time_limit > 0):
        raise InputError.at("--time", None, f"{s.time_limit} s", "give a positive number of seconds")
    if s.top < 1:
        raise InputError.at("--top", None, f"{s.top}", "use at least 1 (default 10)")
    if not 1 <= s.workers <= 64:
        raise InputError.at("--workers", None, f"{s.workers}", "use 1 to 64 processes")
    if not 0 <= s.perturbations <= 1000:
        raise InputError.at("--perturbations", None, f"{s.perturbations}", "use 0 to 1000 (default 8)")


@dataclass(frozen=True, eq=False)
class Grasp:
    """One ranked grasp: the candidate, its pose, the plan there and its robust figures."""

    candidate: int
    approach: int
    depth: float  # m, NaN in near mode
    rotation: np.ndarray  # object → palm
    position: np.ndarray
    wrench: np.ndarray
    result: PlanResult
    robust: Robust


@dataclass
class SearchResult:
    """The ranked grasps and the summary (counters by reason, times, rates)."""

    grasps: list[Grasp]
    summary: JsonObject


def make_context(hand: Hand, columns: tuple[PrimitiveColumn, ...], sq: Superquadric, wrench: np.ndarray,
                 settings: SearchSettings) -> Context:
    """The pose-independent search context (hand cache built once; the load moved to the object frame)."""
    cache = build_hand_cache(hand, settings.plan.samples, settings.plan.seed)
    shape = Superquadric(sq.a, sq.eps, name=sq.name)
    R = np.asarray(sq.rotation, float)
    w = np.asarray(wrench, float)
    w_obj = np.concatenate([R.T @ w[:3], R.T @ w[3:]])
    return Context(hand, tuple(columns), cache, shape, sq.name, w_obj, Planner(settings.plan, explain=False))


def _block(ctx: Context, sq: Superquadric, s: SearchSettings, lo: int, hi: int) -> Candidates:
    """Candidates lo … hi−1 (generated as a prefix, then sliced: the list never depends on blocks)."""
    if s.space.near is not None:
        full = near_candidates(sq.rotation, sq.position, s.seed, hi, s.space)
    else:
        c = ctx.cache
        full = with_file_pose(surface_candidates(ctx.shape, c.axis, c.centre, c.reach, s.seed, hi, s.space),
                              sq.rotation, sq.position, c.axis, s.space, hi)
    return full.take(slice(lo, len(full)))


class _Run:
    """Mutable state of one search: counters, timers, grasps found so far."""

    def __init__(self, settings: SearchSettings) -> None:
        self.s = settings
        self.t0 = time.perf_counter()
        self.times = dict.fromkeys(("hand_cache", "candidates", "screen", "plan", "robust"), 0.0)
        self.rejected = dict.fromkeys((*SCREEN_REASON_NAMES, *PLAN_REASONS, "shallower_standoff", "time_limit"), 0)
        self.tried = 0
        self.screen_passed = 0
        self.planned = 0
        self.perturbed = 0  # grasps re-planned under pose perturbations
        self.duplicates = 0  # force-closure grasps that repeat a better one under the object's symmetry
        self.found: dict[int, tuple[PlanResult, np.ndarray, np.ndarray, int, float]] = {}
        self.first_fc: float | None = None

    def lap(self, stage: str, since: float) -> float:
        now = time.perf_counter()
        self.times[stage] += now - since
        return now

    def out_of_time(self) -> bool:
        return self.s.time_limit is not None and time.perf_counter() - self.t0 >= self.s.time_limit


FIRST_PIECES = (2, 4, 8, 16)  # approaches in the first block's leading pieces (the first grasp comes sooner)


def _pieces(cand: Candidates, first: bool) -> list[Candidates]:
    """The first block cut into growing pieces at approach boundaries, so its first grasps are planned
    before the whole block is screened; the screen keeps per approach, so the outcome is the same."""
    if not first:
        return [cand]
    starts = np.flatnonzero(np.r_[True, np.diff(cand.approach) != 0])  # first candidate of each approach
    cuts, k = [], 0
    for n in FIRST_PIECES:
        k += n
        if k >= len(starts):
            break
        cuts.append(int(starts[k]))
    bounds = [0, *cuts, len(cand)]
    return [cand.take(slice(lo, hi)) for lo, hi in itertools.pairwise(bounds) if hi > lo]


def _screen_and_plan(run: _Run, ctx: Context, pool: Pool, cand: Candidates,
                     deferred: list[Candidates] | None = None) -> None:
    """Screen one block, plan its survivors (in the pool), record every outcome. `deferred` (the first
    block's pieces): only each approach's deepest stand-off is planned now, the others are appended
    there to be planned after the whole block (the same set planned, the first grasp sooner)."""
    t = time.perf_counter()
    sc = screen_block(ctx, cand)
    run.tried += len(cand)
    run.screen_passed += int(np.count_nonzero(sc.code == 0))
    for code, name in SCREEN_REASONS.items():
        run.rejected[name] += int(np.count_nonzero(sc.code == code))
    chosen = deepest_per_approach(cand, sc.code == 0, run.s.per_approach)
    run.rejected["shallower_standoff"] += int(np.count_nonzero(sc.code == 0)) - len(chosen)
    t = run.lap("screen", t)
    chosen = planning_order(cand, chosen)
    if deferred is not None:
        later = standoff_rank(cand, chosen) > 0
        deferred.append(cand.take(chosen[later]))
        chosen = chosen[~later]
    _plan_chosen(run, pool, cand, chosen)
    run.lap("plan", t)


def _plan_chosen(run: _Run, pool: Pool, cand: Candidates, chosen: np.ndarray) -> None:
    """Plan the candidates at positions `chosen` (in that order, in the pool) and record every outcome."""
    n = PLAN_BATCH if pool.workers > 1 else 1  # in process a grasp is recorded as soon as it is planned
    jobs = [(cand.index[chosen[k:k + n]], cand.rotation[chosen[k:k + n]], cand.position[chosen[k:k + n]])
            for k in range(0, len(chosen), n)]
    where = {int(cand.index[j]): j for j in chosen}
    left = len(chosen)
    for batch in pool.map(plan_many, jobs):
        left -= len(batch)
        for i, cat, res in batch:
            run.planned += 1
            if cat != GRASP or res is None:  # plan_many keeps the result of grasps only
                run.rejected[cat] += 1
                continue
            j = where[i]
            run.found[i] = (res, cand.rotation[j], cand.position[j], int(cand.approach[j]), float(cand.depth[j]))
            if run.first_fc is None:
                run.first_fc = time.perf_counter() - run.t0
        if run.out_of_time():  # --time: the rest passed the screen but is not planned
            break
    run.rejected["time_limit"] += left


def _plan_deferred(run: _Run, pool: Pool, deferred: list[Candidates]) -> None:
    """The first block's shallower stand-offs, after its deepest ones (in candidate-piece order)."""
    t = time.perf_counter()
    for cand in deferred:
        if run.out_of_time():
            run.rejected["time_limit"] += len(cand)
            continue
        _plan_chosen(run, pool, cand, np.arange(len(cand)))
    run.lap("plan", t)


def _rank(run: _Run, ctx: Context, pool: Pool) -> list[Grasp]:
    """Nominal order by ε, the disturbance figure of the best few, robust re-planning of those that can
    still reach the top, the final robust order."""
    s = run.s
    t = time.perf_counter()
    ordered = sorted(run.found, key=lambda i: (-run.found[i][0].margin, i))
    nominal = distinct(ordered, {i: (run.found[i][1], run.found[i][2], ctx.wrench(run.found[i][1])) for i in ordered},
                       symmetry(ctx.shape.a, ctx.shape.eps))
    run.duplicates = len(ordered) - len(nominal)
    best = nominal[: ranked_pool(s.top)]
    solver = ctx.planner.solver()
    disturbance: dict[int, float] = {}
    for i in best:
        res, R, p = run.found[i][:3]
        disturbance[i] = disturbance_resisted(ctx.hand, res, Superquadric(ctx.shape.a, ctx.shape.eps, p, R, ctx.name),
                                              solver)
    contenders = _contenders(best, disturbance, s.top)
    run.perturbed = len(contenders)
    jobs = [(s.seed, s.perturbations, s.pose_noise, np.array(contenders[k:k + 2]),
             np.array([run.found[i][1] for i in contenders[k:k + 2]]),
             np.array([run.found[i][2] for i in contenders[k:k + 2]]))
            for k in range(0, len(contenders), 2)]
    robust = {i: dataclasses.replace(r, disturbance=disturbance[i])
              for batch in pool.map(robust_many, jobs) for i, r in batch}
    order = sorted(contenders, key=lambda i: (-robust[i].disturbance, -robust[i].fc_probability,
                                              -robust[i].epsilon_q25, -run.found[i][0].margin, i))
    run.lap("robust", t)
    out = []
    for i in order[: s.top]:
        res, R, p, app, depth = run.found[i]
        out.append(Grasp(i, app, depth, R, p, ctx.wrench(R), res, robust[i]))
    return out


def _contenders(best: list[int], disturbance: dict[int, float], top: int) -> list[int]:
    """The grasps of `best` (in order) that can still rank in the top `top`: the disturbance figure is
    the first key of the robust order, so a grasp with `top` others strictly above it cannot; it is not
    re-planned under perturbations (exact: the printed grasps are the same)."""
    values = sorted(disturbance.values(), reverse=True)
    cut = values[top - 1] if 0 < top <= len(values) else -math.inf
    return [i for i in best if disturbance[i] >= cut]


def search(hand: Hand, columns: tuple[PrimitiveColumn, ...], sq: Superquadric, wrench: np.ndarray,
           settings: SearchSettings | None = None, progress: Callable[[int, int], None] | None = None
           ) -> SearchResult:
    """Search object poses (where the hand should be placed) for force-closure grasps, ranked robustly.

    `sq` is the object at the file's pose (its frame fixes the load's direction and the `--near`
    centre); `wrench` the load there (palm frame). `progress(done, total)` is called after each block.
    """
    s = settings or SearchSettings()
    run = _Run(s)
    t = time.perf_counter()
    ctx = make_context(hand, columns, sq, wrench, s)
    if s.space.direction is None and s.space.cone < np.pi:  # around the file pose's own approach
        d = np.asarray(sq.rotation, float).T @ ctx.cache.axis
        s = dataclasses.replace(s, space=dataclasses.replace(s.space, direction=d))
        run.s = s
    run.lap("hand_cache", t)
    total = s.budget if s.budget is not None else MAX_TIME_CANDIDATES
    block = s.space.depths * 64
    with Pool(ctx, s.workers) as pool:
        for lo in range(0, total, block):
            if run.out_of_time():
                break
            t = time.perf_counter()
            cand = _block(ctx, sq, s, lo, min(lo + block, total))
            run.lap("candidates", t)
            if len(cand) == 0:
                break
            deferred: list[Candidates] | None = [] if lo == 0 else None
            for piece in _pieces(cand, first=lo == 0):
                if run.out_of_time():  # --time: the first block's later pieces are not screened
                    break
                _screen_and_plan(run, ctx, pool, piece, deferred)
            _plan_deferred(run, pool, deferred or [])
            if progress is not None:
                progress(run.tried, total)
        grasps = _rank(run, ctx, pool)
    return SearchResult(grasps, _summary(run, grasps))


def _summary(run: _Run, grasps: list[Grasp]) -> JsonObject:
    """Counters by reason, times per stage, rates (Simox-style)."""
    total = time.perf_counter() - run.t0
    s = run.s
    out: JsonObject = {
        "candidates": run.tried,
        "screen_passed": run.screen_passed,
        "planned": run.planned,
        "rejected": dict(run.rejected),
        "grasps_found": len(run.found),
        "symmetric_duplicates": run.duplicates,
        "returned": len(grasps),
        "robust": {"metric": ROBUST_METRIC, "perturbations": s.perturbations,
                   "pose_noise": {"mm": s.pose_noise[0] * 1e3, "deg": math.degrees(s.pose_noise[1])},
                   "evaluated": min(len(run.found) - run.duplicates, ranked_pool(s.top)),
                   "perturbed": run.perturbed},
        "time_s": {**{k: round(v, 4) for k, v in run.times.items()}, "total": round(total, 4)},
        "rates": {
            "screened_per_s": round(run.tried / run.times["screen"], 1) if run.times["screen"] > 0 else None,
            "grasps_per_s": round(len(run.found) / total, 2) if total > 0 else None,
            "first_grasp_s": None if run.first_fc is None else round(run.first_fc, 4),
        },
    }
    if not grasps:
        out["why_empty"] = why_empty(run)
    return out


def why_empty(run: _Run) -> str:
    """One line: why no grasp was found (the dominant rejection reasons)."""
    if run.tried == 0:
        return "no candidate poses were tried (budget or time too small)"
    top = sorted(((v, k) for k, v in run.rejected.items() if v), reverse=True)[:3]
    parts = ", ".join(f"{k.replace('_', ' ')}: {v}" for v, k in top)
    return f"no force-closure grasp among {run.tried} candidate poses ({parts})"
