"""Contact selection (paper eq. 14, planner.md §4): one point per contact region, maximising ε.

Every region is first thinned to at most `max_points` well-spread points (deterministic farthest-
point sampling). Then, on the same thinned inputs:

- `method="exact"`: when the number of combinations is at most `exhaustive_limit`, an exhaustive
  search made cheap by a bound: for any unit direction u, ε ≤ h(u) = max_i u·w_i (the hull's
  support), and h of a combination is the max over its contacts of per-point supports. Combinations
  are evaluated with qhull in decreasing bound order until the bound drops below the best ε found,
  which returns the maximum-ε combination exactly. Beyond the limit, a best-first heap over
  combinations ranked by a per-point score (how well the inward normal points at the centre) stops
  at the first force-closure combination, then single-finger exchanges improve ε until none does.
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
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np

from eegrasp.planner.closure import (
    MARGIN_TOL,
    Closure,
    ferrari_canny_facets,
    hull_distance,
    primitive_wrenches,
    span_margin,
)

MAX_POINTS = 16
EXHAUSTIVE_LIMIT = 4096  # 16³: three multi-point regions are still searched exactly
HEAP_BUDGET = 400  # combinations popped from the heap before giving up on finding closure
N_DIRECTIONS = 64  # directions used for the support bound (12 axes + 52 fixed pseudo-random)


@dataclass(frozen=True)
class Selection:
    """The chosen contacts: one index per region (into the caller's arrays) and how good they are."""

    indices: tuple[int, ...]
    holds: bool
    margin: float  # Ferrari–Canny ε of the chosen combination (0 when not in force closure)
    distance: float  # distance from the origin to its wrench hull (0 when the origin is inside)
    method: str  # "single" | "exhaustive" | "heap" | "milp"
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
        h = None
        for f, B in enumerate(self.blocks):
            S = np.max(B @ dirs.T, axis=1)[combos[:, f]]
            h = S if h is None else np.maximum(h, S)
        return h

    def nearness(self, combo: tuple[int, ...]) -> tuple[float, float]:
        """(hull distance, −span margin): smaller is nearer to force closure (cached)."""
        cl = self.closure(combo)
        _, d, s = self._cache[combo]
        if d is None:
            W = self.wrenches(combo)
            d = hull_distance(W)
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


def _exhaustive(prob: _Problem) -> Selection:
    """Exact maximum-ε combination by bound-ordered search with cutting directions; nearest if none closes.

    Always evaluates the unevaluated combination with the largest bound; each evaluated hull's
    thinnest facet normals are added as support directions, tightening every other bound. The
    search stops when no bound exceeds the best ε found, so the result is the exact maximum.
    """
    combos, bounds = _all_bounds(prob)
    init = bounds.copy()
    done = np.zeros(len(combos), dtype=bool)
    best, best_eps = None, 0.0
    while True:
        live = np.where(done, -np.inf, bounds)
        j = int(np.argmax(live))
        if live[j] <= max(best_eps, MARGIN_TOL):
            break
        done[j] = True
        combo = tuple(int(v) for v in combos[j])
        cl = prob.closure(combo)
        if cl.holds and cl.margin > best_eps:
            best, best_eps = combo, cl.margin
        if len(prob.last_facets):
            bounds = np.minimum(bounds, prob.combo_support(combos, prob.last_facets).min(axis=1))
    if best is not None:
        return prob.result(best, "exhaustive")
    return prob.result(_nearest(prob, [tuple(int(v) for v in c) for c in combos], init), "exhaustive")


def _nearest(prob: _Problem, combos: list[tuple[int, ...]], bounds: np.ndarray) -> tuple[int, ...]:
    """The combination nearest to force closure, in increasing order of its distance lower bound."""
    lower = np.maximum(0.0, -bounds)
    order = np.argsort(lower, kind="stable")
    best, best_key = None, (np.inf, 0.0)
    for j in order:
        if best is not None and lower[j] > best_key[0]:
            break
        key = prob.nearness(combos[j])
        if key < best_key:
            best, best_key = combos[j], key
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


def _heap(prob: _Problem, budget: int) -> Selection:
    """Best-first search to the first force-closure combination, then single-finger exchanges."""
    current: tuple[int, ...] | None = None
    near, near_key = None, (np.inf, 0.0)
    for popped, combo in enumerate(_heap_order(prob.scores)):
        if popped >= budget:
            break
        if prob.bound(combo) > MARGIN_TOL and prob.closure(combo).holds:
            current = combo
            break
        key = prob.nearness(combo)
        if key < near_key:
            near, near_key = combo, key
    if current is None:  # no closure found: descend on nearness by exchanges from the nearest
        assert near is not None
        improved = True
        while improved:
            improved = False
            for f in range(len(prob.sizes)):
                for i in range(prob.sizes[f]):
                    cand = (*near[:f], i, *near[f + 1 :])
                    if max(0.0, -prob.bound(cand)) >= near_key[0] and near_key[0] > 0:
                        continue
                    if prob.bound(cand) > MARGIN_TOL and prob.closure(cand).holds:
                        current = cand
                        break
                    key = prob.nearness(cand)
                    if key < near_key:
                        near, near_key, improved = cand, key, True
                if current is not None:
                    break
            if current is not None:
                break
        if current is None:
            return prob.result(near, "heap")
    best_eps = prob.closure(current).margin
    improved = True
    while improved:
        improved = False
        for f in range(len(prob.sizes)):
            for i in range(prob.sizes[f]):
                cand = (*current[:f], i, *current[f + 1 :])
                if cand == current or prob.bound(cand) <= best_eps:
                    continue
                cl = prob.closure(cand)
                if cl.holds and cl.margin > best_eps:
                    current, best_eps, improved = cand, cl.margin, True
    return prob.result(current, "heap")


@contextlib.contextmanager
def _stdout_to_stderr() -> Iterator[None]:
    """Send anything a C solver prints on file descriptor 1 to stderr (stdout is data only)."""
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        yield
        return
    saved = os.dup(fd)
    try:
        os.dup2(sys.stderr.fileno(), fd)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, fd)
        os.close(saved)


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
    import cvxpy as cp

    nf = len(prob.sizes)
    W = np.concatenate([B.reshape(-1, 6) for B in prob.blocks], axis=0)  # (R, 6)
    r = prob.blocks[0].shape[1]
    R = W.shape[0]
    owner = np.concatenate(
        [np.repeat(np.arange(k) + sum(prob.sizes[:f]), r) for f, k in enumerate(prob.sizes)]
    )
    nz = sum(prob.sizes)
    E = np.zeros((R, nz))  # row j of W belongs to point owner[j]
    E[np.arange(R), owner] = 1.0
    starts = np.cumsum((0, *prob.sizes))

    def pick(z: cp.Variable) -> list:
        """One point per region."""
        return [cp.sum(z[starts[f] : starts[f + 1]]) == 1 for f in range(nf)]

    def solve(problem: cp.Problem) -> None:
        """Solve with HiGHS, keeping its output off stdout."""
        with _stdout_to_stderr():
            problem.solve(solver=cp.HIGHS, verbose=False, time_limit=time_limit)

    def decode(zv: np.ndarray) -> tuple[int, ...]:
        """The thinned indices the binaries chose."""
        return tuple(int(np.argmax(zv[starts[f] : starts[f + 1]])) for f in range(nf))

    # stage B first when closure is possible: it decides closure and ranks closed combinations
    z = cp.Variable(nz, boolean=True)
    t = cp.Variable(nonneg=True)
    lam = cp.Variable((12, R), nonneg=True)
    cons = [*pick(z), t <= 10.0]
    for d in range(12):
        k, s = d // 2, (1.0 if d % 2 == 0 else -1.0)
        target = np.zeros(6)
        target[k] = s
        cons += [W.T @ lam[d] == target * t, cp.sum(lam[d]) <= 1, lam[d] <= E @ z]
    stage_b = cp.Problem(cp.Maximize(t), cons)
    solve(stage_b)
    if stage_b.status in ("optimal", "optimal_inaccurate") and t.value is not None and t.value > MARGIN_TOL:
        combo = decode(z.value)
        if prob.closure(combo).holds:
            return prob.result(combo, "milp")
    # stage A: eq. 14 proper, min ‖Σ λ w‖₁ over the simplex, big-M on λ ≤ z
    z = cp.Variable(nz, boolean=True)
    lam = cp.Variable(R, nonneg=True)
    s = cp.Variable(6, nonneg=True)
    expr = W.T @ lam
    stage_a = cp.Problem(
        cp.Minimize(cp.sum(s)), [*pick(z), cp.sum(lam) == 1, lam <= E @ z, expr <= s, -expr <= s]
    )
    solve(stage_a)
    if z.value is None:
        raise RuntimeError(f"the contact-selection MILP did not solve (status {stage_a.status})")
    return prob.result(decode(z.value), "milp")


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
