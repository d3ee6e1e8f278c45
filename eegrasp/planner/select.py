"""Contact selection (paper eq. 14, planner.md §4): one point per contact region, maximising ε.

Every region is first thinned to at most `max_points` well-spread points (deterministic farthest-
point sampling). Then, on the same thinned inputs:

- `method="exact"`: when the number of combinations is at most `exhaustive_limit`, an exhaustive
  search made cheap by a bound: for any unit direction u, ε ≤ h(u) = max_i u·w_i (the hull's
  support), and h of a combination is the max over its contacts of per-point supports. Combinations
  are evaluated with qhull in decreasing bound order until the bound drops below the best ε found,
  which returns the maximum-ε combination exactly. Beyond the limit, a best-first heap over
  combinations ranked by a per-point score (how well the inward normal points at the centre) finds
  the first force-closure combinations, then exchanges improve ε: each pair of fingers in turn is
  re-chosen by the same exact bounded search with the others fixed, until no pair improves.
- `method="milp"`: the paper's own big-M mixed-integer formulation, solved by HiGHS through cvxpy.

When no combination is in force closure, the nearest one is kept (smallest distance from the origin
to its hull, ties among rank-deficient sets broken by the margin inside their span) with
`holds=False`, as the paper does.
"""

from __future__ import annotations

import contextlib
import heapq
import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import cvxpy as cp

from eegrasp.planner.closure import (
    MARGIN_TOL,
    Closure,
    ferrari_canny_facets,
    nearest_point,
    primitive_wrenches,
    span_margin,
)

MAX_POINTS = 16
EXHAUSTIVE_LIMIT = 65536  # 16⁴: four multi-point regions are still searched exactly (pruned)
HEAP_BUDGET = 400  # combinations popped from the heap before giving up on finding closure
HEAP_STARTS = 2  # force-closure seeds the heap search climbs from
N_DIRECTIONS = 64  # directions used for the support bound (12 axes + 52 fixed pseudo-random)


@dataclass(frozen=True)
class Selection:
    """The chosen contacts: one index per region (into the caller's arrays) and how good they are."""

    indices: tuple[int, ...]
    holds: bool
    margin: float  # Ferrari–Canny ε of the chosen combination (0 when not in force closure)
    distance: float  # distance from the origin to its wrench hull (0 when the origin is inside)
    method: str  # "single" | "exhaustive" | "heap" | "milp" | "milp (time limit: best incumbent)"
    evaluated: int  # combinations whose ε or distance was actually computed


def farthest_point_sampling(points: np.ndarray, k: int) -> np.ndarray:
    """Indices of ≤ k well-spread points: start nearest the centroid, then repeatedly the farthest.

    Deterministic (ties go to the lowest index), returned sorted so the original order is kept.
    """
    p = np.atleast_2d(np.asarray(points, dtype=float))
    n = p.shape[0]
    if n <= k:
        return np.arange(n)
    first = int(np.argmin(np.linalg.norm(p - p.mean(axis=0), axis=1)))
    chosen = [first]
    dist = np.linalg.norm(p - p[first], axis=1)
    for _ in range(k - 1):
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(p - p[nxt], axis=1))
    return np.sort(np.array(chosen))


def _directions() -> np.ndarray:
    """Fixed unit directions in wrench space: ±e_k and a seeded pseudo-random set."""
    rng = np.random.default_rng(0)
    r = rng.standard_normal((N_DIRECTIONS - 12, 6))
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    return np.vstack([np.eye(6), -np.eye(6), r])


_DIRS = _directions()


class _Problem:
    """Per-region thinned points and their primitive-wrench blocks, with cached evaluations."""

    def __init__(
        self,
        points: Sequence[np.ndarray],
        normals_in: Sequence[np.ndarray],
        mu: Sequence[float] | float,
        center: np.ndarray,
        rho: float,
        m: int,
        model: str,
        gamma: Sequence[float] | float | None,
        phase: float,
        max_points: int,
    ) -> None:
        nf = len(points)
        if nf == 0 or len(normals_in) != nf:
            raise ValueError("one normal array per region is needed, and at least one region")
        mus = np.broadcast_to(np.asarray(mu, dtype=float), (nf,))
        gammas = None if gamma is None else np.broadcast_to(np.asarray(gamma, dtype=float), (nf,))
        self.keep: list[np.ndarray] = []  # thinned index → original index, per region
        self.blocks: list[np.ndarray] = []  # (k_f, r, 6) primitive wrenches per thinned point
        self.scores: list[np.ndarray] = []
        c = np.asarray(center, dtype=float)
        for f in range(nf):
            P = np.atleast_2d(np.asarray(points[f], dtype=float))
            N = np.atleast_2d(np.asarray(normals_in[f], dtype=float))
            if P.shape[0] == 0 or P.shape != N.shape:
                raise ValueError(f"region {f}: points and normals must be non-empty (k,3) arrays of one size")
            idx = farthest_point_sampling(P, max_points)
            P, N = P[idx], N[idx]
            W = primitive_wrenches(
                P, N, mus[f], c, rho, m, model, None if gammas is None else gammas[f], phase
            )
            self.keep.append(idx)
            self.blocks.append(W.reshape(len(idx), -1, 6))
            arm = c - P
            nrm = np.linalg.norm(arm, axis=1)
            unit_n = N / np.linalg.norm(N, axis=1, keepdims=True)
            self.scores.append(
                np.where(nrm > 0, np.sum(unit_n * arm, axis=1) / np.where(nrm > 0, nrm, 1), 1.0)
            )
        self.sizes = tuple(len(k) for k in self.keep)
        # per-point support along each fixed direction: max over the point's primitive wrenches
        self.support = [np.max(B @ _DIRS.T, axis=1) for B in self.blocks]  # (k_f, nd)
        self._cache: dict[tuple[int, ...], tuple[Closure, float | None, float | None]] = {}
        self.evaluated = 0
        self.last_facets = np.zeros((0, 6))
        self.last_point = np.zeros(6)

    def wrenches(self, combo: tuple[int, ...]) -> np.ndarray:
        """All primitive wrenches of one combination (thinned indices)."""
        return np.concatenate([B[i] for B, i in zip(self.blocks, combo, strict=True)], axis=0)

    def bound(self, combo: tuple[int, ...]) -> float:
        """Upper bound on ε (and −bound is a lower bound on the hull distance) from the support."""
        h = np.max(np.stack([S[i] for S, i in zip(self.support, combo, strict=True)]), axis=0)
        return float(h.min())

    def closure(self, combo: tuple[int, ...]) -> Closure:
        """ε of a combination (cached; counts evaluations); its thinnest facet normals are kept."""
        got = self._cache.get(combo)
        if got is None:
            self.evaluated += 1
            cl, self.last_facets = ferrari_canny_facets(self.wrenches(combo))
            got = (cl, None, None)
            self._cache[combo] = got
        return got[0]

    def combo_support(self, combos: np.ndarray, dirs: np.ndarray) -> np.ndarray:
        """Support h(u) (n, d) of many combinations (n, nf) along directions dirs (d, 6)."""
        h = np.max(self.blocks[0] @ dirs.T, axis=1)[combos[:, 0]]
        for f in range(1, len(self.blocks)):
            h = np.maximum(h, np.max(self.blocks[f] @ dirs.T, axis=1)[combos[:, f]])
        return h

    def nearness(self, combo: tuple[int, ...]) -> tuple[float, float]:
        """(hull distance, −span margin): smaller is nearer to force closure (cached)."""
        cl = self.closure(combo)
        _, d, s = self._cache[combo]
        if d is None or s is None:
            W = self.wrenches(combo)
            d, x = nearest_point(W)
            self.last_point = x
            s = span_margin(W) if d == 0.0 else 0.0
            self._cache[combo] = (cl, d, s)
        return d, -float(s)

    def result(self, combo: tuple[int, ...], method: str) -> Selection:
        """Selection for a thinned combination, in the caller's original indices."""
        cl = self.closure(combo)
        dist = 0.0 if cl.holds else self.nearness(combo)[0]
        orig = tuple(int(k[i]) for k, i in zip(self.keep, combo, strict=True))
        return Selection(orig, cl.holds, cl.margin if cl.holds else 0.0, dist, method, self.evaluated)


def _all_bounds(prob: _Problem) -> tuple[np.ndarray, np.ndarray]:
    """Every combination (n, nf) in lexicographic order and its support bound on ε."""
    grids = np.meshgrid(*[np.arange(k) for k in prob.sizes], indexing="ij")
    combos = np.stack([g.reshape(-1) for g in grids], axis=1)
    return combos, prob.combo_support(combos, _DIRS).min(axis=1)


def _best_closed(
    prob: _Problem, combos: np.ndarray, floor: float = 0.0, bounds: np.ndarray | None = None
) -> tuple[tuple[int, ...] | None, float]:
    """The maximum-ε combination among `combos` (n, nf) if its ε beats `floor`, by bound-ordered search.

    Always evaluates the live combination with the largest bound; each evaluated hull's thinnest
    facet normals become new support directions that tighten every remaining bound; the search
    stops when no bound exceeds the best ε, which is then the exact maximum over `combos`.
    """
    if bounds is None:
        bounds = prob.combo_support(combos, _DIRS).min(axis=1)
    alive = np.flatnonzero(bounds > max(floor, MARGIN_TOL))
    live = bounds[alive]
    best, best_eps = None, floor
    while len(alive):
        j = int(np.argmax(live))
        combo = tuple(int(v) for v in combos[alive[j]])
        cl = prob.closure(combo)
        if cl.holds and cl.margin > best_eps:
            best, best_eps = combo, cl.margin
        keep = np.ones(len(alive), dtype=bool)
        keep[j] = False
        if len(prob.last_facets):
            live = np.minimum(live, prob.combo_support(combos[alive], prob.last_facets).min(axis=1))
        keep &= live > max(best_eps, MARGIN_TOL)
        alive, live = alive[keep], live[keep]
    return best, best_eps


def _exhaustive(prob: _Problem) -> Selection:
    """Exact maximum-ε combination over all combinations; the nearest one if none closes."""
    combos, bounds = _all_bounds(prob)
    best, _ = _best_closed(prob, combos, bounds=bounds)
    if best is not None:
        return prob.result(best, "exhaustive")
    return prob.result(_nearest(prob, combos, bounds), "exhaustive")


def _nearest(prob: _Problem, combos: np.ndarray, bounds: np.ndarray) -> tuple[int, ...]:
    """The combination nearest to force closure, searched in increasing order of a distance lower bound.

    For any unit u, dist(0, conv W) ≥ −h(u): the initial bounds come from the fixed directions, and
    each evaluated combination's nearest point x adds the cut u = −x/|x|. Ties at distance 0
    (rank-deficient sets) are broken by the margin inside their span.
    """
    alive = np.arange(len(combos))
    lower = np.maximum(0.0, -bounds)
    best, best_key = None, (np.inf, 0.0)
    while len(alive):
        j = int(np.argmin(lower))
        combo = tuple(int(v) for v in combos[alive[j]])
        key = prob.nearness(combo)
        if key < best_key:
            best, best_key = combo, key
        keep = np.ones(len(alive), dtype=bool)
        keep[j] = False
        nx = float(np.linalg.norm(prob.last_point))
        if nx > 0:
            u = -prob.last_point[None, :] / nx
            lower = np.maximum(lower, -prob.combo_support(combos[alive], u)[:, 0])
        keep &= lower <= best_key[0]
        alive, lower = alive[keep], lower[keep]
    assert best is not None
    return best


def _heap_order(scores: list[np.ndarray]) -> Iterator[tuple[int, ...]]:
    """Combinations (of sorted-rank tuples mapped back to indices) in decreasing total score."""
    ranks = [np.argsort(-s, kind="stable") for s in scores]
    sorted_s = [s[r] for s, r in zip(scores, ranks, strict=True)]
    start = (0,) * len(scores)
    heap = [(-sum(float(s[0]) for s in sorted_s), start)]
    seen = {start}
    while heap:
        _, pos = heapq.heappop(heap)
        yield tuple(int(r[p]) for r, p in zip(ranks, pos, strict=True))
        for f in range(len(pos)):
            if pos[f] + 1 < len(ranks[f]):
                nxt = (*pos[:f], pos[f] + 1, *pos[f + 1 :])
                if nxt not in seen:
                    seen.add(nxt)
                    total = sum(float(s[p]) for s, p in zip(sorted_s, nxt, strict=True))
                    heapq.heappush(heap, (-total, nxt))


def _climb(prob: _Problem, current: tuple[int, ...]) -> tuple[tuple[int, ...], float]:
    """Improve ε by exchanging the points of two fingers at a time (each pair searched exactly)."""
    best_eps = prob.closure(current).margin
    nf = len(prob.sizes)
    pairs = [(f, g) for f in range(nf) for g in range(f + 1, nf)] or [(0, 0)]
    improved = True
    while improved:
        improved = False
        for f, g in pairs:
            gi, gj = np.meshgrid(np.arange(prob.sizes[f]), np.arange(prob.sizes[g]), indexing="ij")
            sub = np.tile(np.array(current), (gi.size, 1))
            sub[:, f] = gi.ravel()
            sub[:, g] = gj.ravel()
            cand, eps = _best_closed(prob, sub, best_eps)
            if cand is not None and eps > best_eps:
                current, best_eps, improved = cand, eps, True
    return current, best_eps


def _heap(prob: _Problem, budget: int, starts: int = HEAP_STARTS) -> Selection:
    """Best-first search in per-point score order for force-closure combinations, then exchanges.

    The first `starts` force-closure combinations met within the budget each seed a pairwise
    exchange climb; the best climb wins. Without any, the nearest combination seen seeds an
    exchange descent on the distance (which may still run into closure).
    """
    seeds: list[tuple[int, ...]] = []
    near, near_key = None, (np.inf, 0.0)
    for popped, combo in enumerate(_heap_order(prob.scores)):
        if popped >= budget or len(seeds) >= starts:
            break
        if prob.bound(combo) > MARGIN_TOL and prob.closure(combo).holds:
            seeds.append(combo)
            continue
        if not seeds:
            key = prob.nearness(combo)
            if key < near_key:
                near, near_key = combo, key
    if not seeds:  # no closure found: descend on nearness by exchanges from the nearest
        assert near is not None
        improved = True
        while improved and not seeds:
            improved = False
            for f in range(len(prob.sizes)):
                for i in range(prob.sizes[f]):
                    cand = (*near[:f], i, *near[f + 1 :])
                    if near_key[0] > 0 and max(0.0, -prob.bound(cand)) >= near_key[0]:
                        continue
                    if prob.bound(cand) > MARGIN_TOL and prob.closure(cand).holds:
                        seeds.append(cand)
                        break
                    key = prob.nearness(cand)
                    if key < near_key:
                        near, near_key, improved = cand, key, True
                if seeds:
                    break
        if not seeds:
            return prob.result(near, "heap")
    best, best_eps = None, -1.0
    for seed in seeds:
        combo, eps = _climb(prob, seed)
        if eps > best_eps:
            best, best_eps = combo, eps
    assert best is not None
    return prob.result(best, "heap")


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Discard what a C solver prints on file descriptor 1 (its banner): stdout carries data only.

    Works at the descriptor level, so output from C code is caught too; the solver's verdict comes
    back through its status, not its log.
    """
    try:
        sys.stdout.flush()
    except (AttributeError, OSError, ValueError):
        pass
    try:
        saved = os.dup(1)
    except OSError:
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)
        os.close(devnull)


@dataclass(frozen=True)
class _MilpLayout:
    """The thinned regions as one MILP: all primitive wrenches stacked, their owning points, region offsets."""

    W: np.ndarray  # (R, 6) every primitive wrench of every thinned point
    E: np.ndarray  # (R, nz) row j of W belongs to point owner[j]
    starts: np.ndarray  # (nf + 1,) offset of each region's binaries
    nf: int
    nz: int

    @classmethod
    def of(cls, prob: _Problem) -> _MilpLayout:
        """Stack the problem's blocks and index which point owns each wrench."""
        W = np.concatenate([B.reshape(-1, 6) for B in prob.blocks], axis=0)
        r = prob.blocks[0].shape[1]
        owner = np.concatenate(
            [np.repeat(np.arange(k) + sum(prob.sizes[:f]), r) for f, k in enumerate(prob.sizes)]
        )
        nz = sum(prob.sizes)
        E = np.zeros((W.shape[0], nz))
        E[np.arange(W.shape[0]), owner] = 1.0
        return cls(W, E, np.cumsum((0, *prob.sizes)), len(prob.sizes), nz)

    def pick(self, z: cp.Variable) -> list[cp.Constraint]:
        """One point per region."""
        import cvxpy as cp

        return [cp.sum(z[self.starts[f] : self.starts[f + 1]]) == 1 for f in range(self.nf)]

    def decode(self, zv: np.ndarray) -> tuple[int, ...]:
        """The thinned indices the binaries chose."""
        return tuple(int(np.argmax(zv[self.starts[f] : self.starts[f + 1]])) for f in range(self.nf))


@dataclass
class _HighsRun:
    """Solves with HiGHS under a time limit and remembers whether any solve stopped at it."""

    time_limit: float
    limited: bool = False

    def solve(self, problem: cp.Problem) -> None:
        """Solve with HiGHS, its banner discarded; note a stop at the time limit."""
        import cvxpy as cp

        with _quiet_stdout(), warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # cvxpy's "may be inaccurate" on a time-out
            problem.solve(solver=cp.HIGHS, verbose=False, time_limit=self.time_limit)
        if problem.status != "optimal":
            self.limited = True

    def label(self) -> str:
        """The method name, saying when HiGHS returned its best incumbent at the time limit."""
        return "milp (time limit: best incumbent)" if self.limited else "milp"


def _milp_margin(lay: _MilpLayout, run: _HighsRun) -> tuple[int, ...] | None:
    """Stage B: the combination with the largest cross-polytope margin t > 0, or None (no closure)."""
    import cvxpy as cp

    z = cp.Variable(lay.nz, boolean=True)
    t = cp.Variable(nonneg=True)
    lam = cp.Variable((12, lay.W.shape[0]), nonneg=True)
    cons = [*lay.pick(z), t <= 10.0]
    for d in range(12):
        k, sign = d // 2, (1.0 if d % 2 == 0 else -1.0)
        target = np.zeros(6)
        target[k] = sign
        cons += [lay.W.T @ lam[d] == target * t, cp.sum(lam[d]) <= 1, lam[d] <= lay.E @ z]
    stage_b = cp.Problem(cp.Maximize(t), cons)
    run.solve(stage_b)
    zv = z.value
    if (
        stage_b.status in ("optimal", "optimal_inaccurate")
        and t.value is not None
        and t.value > MARGIN_TOL
        and zv is not None
    ):
        return lay.decode(zv)
    return None


def _milp_nearest(lay: _MilpLayout, run: _HighsRun) -> tuple[int, ...]:
    """Stage A, eq. 14 proper: min ‖Σ λ w‖₁ over the simplex, big-M on λ ≤ z."""
    import cvxpy as cp

    z = cp.Variable(lay.nz, boolean=True)
    lam = cp.Variable(lay.W.shape[0], nonneg=True)
    s = cp.Variable(6, nonneg=True)
    expr = lay.W.T @ lam
    stage_a = cp.Problem(
        cp.Minimize(cp.sum(s)), [*lay.pick(z), cp.sum(lam) == 1, lam <= lay.E @ z, expr <= s, -expr <= s]
    )
    run.solve(stage_a)
    if z.value is None:
        raise RuntimeError(f"the contact-selection MILP did not solve (status {stage_a.status})")
    return lay.decode(z.value)


def _milp(prob: _Problem, time_limit: float) -> Selection:
    """The paper's eq. 14 as big-M MILPs (cvxpy + HiGHS) on the thinned regions.

    z_fi ∈ {0,1} picks one point per region (Σ_i z_fi = 1); λ weights the primitive wrenches,
    λ_fij ≤ M·z_fi with M = 1 (the weights are at most 1). Stage A is eq. 14 with q = 0:
    minimise the L1 norm of Σ λw over λ on the simplex — the combination nearest to closure.
    When that distance is 0, stage B maximises the cross-polytope margin t (every ±t·e_k a
    combination with Σλ ≤ 1 of the chosen points' wrenches, the LP test of closure.py), which
    separates true closure (t > 0) from rank-deficient sets eq. 14 alone accepts and ranks
    closed grasps by a bound of ε (t/√6 ≤ ε ≤ t). The chosen combination's ε is then measured by
    qhull, exactly as for `exact`.
    """
    lay = _MilpLayout.of(prob)
    run = _HighsRun(time_limit)
    # stage B first when closure is possible: it decides closure and ranks closed combinations
    combo = _milp_margin(lay, run)
    if combo is not None and prob.closure(combo).holds:
        return prob.result(combo, run.label())
    return prob.result(_milp_nearest(lay, run), run.label())


def select_contacts(
    points: Sequence[np.ndarray],
    normals_in: Sequence[np.ndarray],
    mu: Sequence[float] | float,
    center: np.ndarray,
    rho: float,
    m: int = 8,
    model: str = "point",
    gamma: Sequence[float] | float | None = None,
    method: str = "exact",
    max_points: int = MAX_POINTS,
    exhaustive_limit: int = EXHAUSTIVE_LIMIT,
    phase: float = 0.0,
    heap_budget: int = HEAP_BUDGET,
    milp_time_limit: float = 120.0,
) -> Selection:
    """Choose one contact per region maximising the Ferrari–Canny ε (eq. 14).

    `points[f]`, `normals_in[f]`: region f's candidate points (k_f, 3) and INWARD unit normals,
    palm frame; `mu[f]` its friction coefficient, `gamma[f]` its torsional friction (soft model).
    `center` and `rho` define the wrench space (closure.py). Returned indices refer to the
    caller's arrays (thinning is internal).
    """
    if method not in ("exact", "milp"):
        raise ValueError(f"unknown contact method {method!r} (use exact or milp)")
    prob = _Problem(points, normals_in, mu, center, rho, m, model, gamma, phase, max_points)
    n_combos = int(np.prod(prob.sizes, dtype=np.int64))
    if n_combos == 1:
        return prob.result((0,) * len(prob.sizes), "single")
    if method == "milp":
        return _milp(prob, milp_time_limit)
    if n_combos <= exhaustive_limit:
        return _exhaustive(prob)
    return _heap(prob, heap_budget)
