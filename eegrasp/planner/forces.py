"""Force distribution (paper eq. 19): contact forces that balance the load inside cones and limits.

Each contact force is a non-negative combination of the m edges of the inscribed friction pyramid,
`f_i = Σ_j λ_ij (n_i + μ_i (cos θ_j t1 + sin θ_j t2))` with θ_j = 2πj/m — every edge has a unit
normal component, so the normal force is `Σ_j λ_ij` and the tangential part stays inside the true
cone. Soft-finger contacts add a torsion moment `m_i n_i` with `|m_i| ≤ γ_i f_n,i`.

Constraints: `f_min ≤ f_n,i ≤ f_max,i` (push only, keep contact), `τ_L ≤ Σ J_aᵢᵀ f_i ≤ τ_U` with
the bounds from both the torque limit and the motor headroom (`τ_a ≤ K_a (q_max − q_contact)`,
`τ_a ≥ K_a (q_min − q_contact)`), and equilibrium `G f + w = 0` (w is the external load on the
object; f the forces the fingers apply on it).

Equilibrium leaves internal forces free, so the objective is the regulariser
`‖f‖² + Σ (m_i/ρ)²` (minimal grip force): strictly convex in the forces and moments, hence a
unique solution. When equilibrium is infeasible, a second problem (`min ‖G f + w‖² + 10⁻¹⁰ ‖f‖²`
under the same cones and limits) gives the smallest residual for the report.

Both problems are cvxpy problems built once per shape (contacts, edges, actuators, model) with
Parameters (DPP) and re-solved with Clarabel; the cache lives in the `ForceSolver`. Torsion moments
are not mapped to joint torques (the hand API has translational point Jacobians only).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import clarabel
import numpy as np
from scipy import sparse

from eegrasp.arrays import cross

if TYPE_CHECKING:
    import cvxpy as cp

BIG = 1e6  # stands for "no bound" inside parameters, which cannot be infinite
NEAREST_REG = 1e-10  # regulariser weight of the nearest-residual problem (small: the residual comes first)


def tangent_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic tangents: t1 = the least-aligned axis (ties → lower index) projected, t2 = n × t1.

    The same convention as the force-closure wrenches, so the plan's pyramid is the one its margin
    was measured on.
    """
    n = np.asarray(normal, dtype=float)
    k = int(np.argmin(np.abs(n) + np.arange(3) * 1e-12))
    t1 = np.eye(3)[k] - n[k] * n
    t1 /= np.linalg.norm(t1)
    return t1, cross(n, t1)


def pyramid_edges(normal: np.ndarray, mu: float, m: int) -> np.ndarray:
    """The m edges `n + μ(cos θ_j t1 + sin θ_j t2)` of the inscribed friction pyramid, as (3, m)."""
    n = np.asarray(normal, dtype=float)
    t1, t2 = tangent_basis(n)
    th = 2.0 * np.pi * np.arange(m) / m
    return n[:, None] + mu * (np.outer(t1, np.cos(th)) + np.outer(t2, np.sin(th)))


@dataclass(frozen=True)
class ForceInput:
    """Everything eq. 19 needs about one grasp, in the palm frame and SI units."""

    points: np.ndarray  # (n, 3) contact points
    normals: np.ndarray  # (n, 3) unit normals pointing INTO the object
    friction: np.ndarray  # (n,) μ
    torsion_friction: np.ndarray  # (n,) γ (m); used by the soft model only
    centre: np.ndarray  # (3,) where the wrench acts (object centre)
    wrench: np.ndarray  # (6,) external load on the object [force; moment]
    jacobians: np.ndarray  # (n, 3, na) ∂p_i/∂q_a
    tau_lower: np.ndarray  # (na,)
    tau_upper: np.ndarray  # (na,)
    f_min: float  # minimal normal force (N)
    f_max: np.ndarray  # (n,) maximal normal force (N), inf = unbounded
    length_scale: float  # ρ: weighs torsion moments against forces in the regulariser


@dataclass(frozen=True)
class ForceSolution:
    """Forces and moments found, whether they balance the load, and the solver's effort."""

    feasible: bool  # equilibrium with every constraint holds
    forces: np.ndarray  # (n, 3) on the object
    normal_forces: np.ndarray  # (n,)
    torsion: np.ndarray  # (n,) moment about each inward normal (0 for point contacts)
    actuator_torque: np.ndarray  # (na,) Σ J_aᵢᵀ f_i
    residual: float  # ‖G f + w‖ (forces and moments in N and N·m)
    solver_status: str
    solve_ms: float


def torque_bounds(
    q_contact: np.ndarray, stiffness: np.ndarray, lower: np.ndarray, upper: np.ndarray,
    torque_limit: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """τ_L, τ_U from the torque limit and the motor headroom K_a (q_lim − q_contact)."""
    k = np.asarray(stiffness, dtype=float)
    hi = k * (np.asarray(upper, dtype=float) - q_contact)
    lo = k * (np.asarray(lower, dtype=float) - q_contact)
    if torque_limit is not None:
        lim = np.abs(np.asarray(torque_limit, dtype=float))
        hi = np.minimum(hi, lim)
        lo = np.maximum(lo, -lim)
    return lo, hi


@dataclass
class _Built:
    """One cvxpy problem pair of a fixed shape, with its parameters."""

    x: cp.Variable
    params: dict[str, cp.Parameter]
    balance: cp.Problem
    nearest: cp.Problem


@dataclass
class ForceSolver:
    """Solves eq. 19, reusing one DPP-compiled cvxpy problem per problem shape."""

    cone_edges: int = 8
    soft: bool = False
    solver: str = "CLARABEL"
    backend: str = "clarabel"  # "clarabel": direct sparse call; "cvxpy": DPP-compiled problems
    _cache: dict[tuple[int, int], _Built] = field(default_factory=dict, repr=False)

    def _build(self, n: int, na: int) -> _Built:
        """Build the equilibrium QP and the nearest-residual QP for n contacts and na actuators."""
        import cvxpy as cp  # only this backend needs it (its import costs ~0.3 s)

        m = self.cone_edges
        nl = n * m
        nt = n if self.soft else 0
        x = cp.Variable(nl + nt)
        lam = x[:nl]
        p = {
            "E": cp.Parameter((3 * n, nl)),  # block-diagonal pyramid edges
            "A": cp.Parameter((6, nl + nt)),  # G applied to x
            "w": cp.Parameter(6),
            "Tq": cp.Parameter((na, nl)),  # Σ J_aᵢᵀ E_i
            "tl": cp.Parameter(na),
            "tu": cp.Parameter(na),
            "fmin": cp.Parameter(n),
            "fmax": cp.Parameter(n),
        }
        S = np.kron(np.eye(n), np.ones((1, m)))  # per-contact normal force
        fn = S @ lam
        tq = p["Tq"] @ lam
        cons = [lam >= 0, fn >= p["fmin"], fn <= p["fmax"], tq >= p["tl"], tq <= p["tu"]]
        reg = cp.sum_squares(p["E"] @ lam)
        if self.soft:
            p["gamma"] = cp.Parameter(n, nonneg=True)
            p["irho"] = cp.Parameter(nonneg=True)
            t = x[nl:]
            cons += [t <= cp.multiply(p["gamma"], fn), -t <= cp.multiply(p["gamma"], fn)]
            reg = reg + cp.sum_squares(p["irho"] * t)
        balance = cp.Problem(cp.Minimize(reg), [*cons, p["A"] @ x + p["w"] == 0])
        nearest = cp.Problem(cp.Minimize(cp.sum_squares(p["A"] @ x + p["w"]) + NEAREST_REG * reg), cons)
        return _Built(x, p, balance, nearest)

    def _solve_cvxpy(
        self, E: np.ndarray, A: np.ndarray, Tq: np.ndarray, data: ForceInput, n: int, na: int
    ) -> tuple[np.ndarray | None, bool, str]:
        """Set the cached DPP problem's parameters and solve it (then the nearest one if needed)."""
        key = (n, na)
        if key not in self._cache:
            self._cache[key] = self._build(n, na)
        b = self._cache[key]
        pv = b.params
        pv["E"].value = E
        pv["A"].value = A
        pv["w"].value = np.asarray(data.wrench, dtype=float)
        pv["Tq"].value = Tq
        pv["tl"].value = np.maximum(data.tau_lower, -BIG)
        pv["tu"].value = np.minimum(data.tau_upper, BIG)
        pv["fmin"].value = np.full(n, float(data.f_min))
        pv["fmax"].value = np.minimum(np.where(np.isfinite(data.f_max), data.f_max, BIG), BIG)
        if self.soft:
            pv["gamma"].value = np.asarray(data.torsion_friction, dtype=float)
            pv["irho"].value = 1.0 / float(data.length_scale)
        feasible = _run(b.balance, self.solver)
        status = b.balance.status
        if not feasible:
            _run(b.nearest, self.solver)
            status = f"{status}; nearest: {b.nearest.status}"
        return b.x.value, feasible, status

    def solve(self, data: ForceInput) -> ForceSolution:
        """Find the unique minimal-norm forces balancing `data.wrench`, or the nearest ones."""
        t0 = time.perf_counter()
        n = len(data.points)
        na = data.jacobians.shape[2]
        m = self.cone_edges
        edges = [pyramid_edges(data.normals[i], float(data.friction[i]), m) for i in range(n)]
        E = np.zeros((3 * n, n * m))
        A = np.zeros((6, n * m + (n if self.soft else 0)))
        Tq = np.zeros((na, n * m))
        for i, Ei in enumerate(edges):
            r = data.points[i] - data.centre
            E[3 * i : 3 * i + 3, i * m : (i + 1) * m] = Ei
            A[:3, i * m : (i + 1) * m] = Ei
            A[3:, i * m : (i + 1) * m] = cross(r, Ei.T).T
            Tq[:, i * m : (i + 1) * m] = data.jacobians[i].T @ Ei
            if self.soft:
                A[3:, n * m + i] = data.normals[i]
        if self.backend == "clarabel":
            x, feasible, status = _solve_clarabel(E, A, Tq, data, self.soft, m)
        else:
            x, feasible, status = self._solve_cvxpy(E, A, Tq, data, n, na)
        if x is None:  # the constraints alone (cones, f_min, torque bounds) admit no forces
            return ForceSolution(
                False, np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros(na),
                float(np.linalg.norm(data.wrench)), status, (time.perf_counter() - t0) * 1e3,
            )
        lam = np.maximum(x[: n * m], 0.0)
        forces = (E @ lam).reshape(n, 3)
        fn = lam.reshape(n, m).sum(axis=1)
        torsion = np.asarray(x[n * m :], dtype=float) if self.soft else np.zeros(n)
        if self.soft:
            torsion = np.clip(torsion, -data.torsion_friction * fn, data.torsion_friction * fn)
        res = A @ np.concatenate([lam, torsion if self.soft else np.zeros(0)]) + data.wrench
        residual = float(np.linalg.norm(res))
        tau = Tq @ lam
        scale = 1.0 + float(np.linalg.norm(data.wrench)) + float(np.sum(fn))
        feasible = feasible and residual <= 1e-6 * scale
        return ForceSolution(
            feasible, forces, fn, torsion + 0.0, tau, residual, status, (time.perf_counter() - t0) * 1e3
        )


def _run(problem: cp.Problem, solver: str) -> bool:
    """Solve quietly; True when the solver reports an (accurate or nearly) optimal point."""
    import cvxpy as cp

    try:
        problem.solve(solver=solver, verbose=False)
    except cp.SolverError:
        return False
    return problem.status in ("optimal", "optimal_inaccurate")


def _solve_clarabel(
    E: np.ndarray, A: np.ndarray, Tq: np.ndarray, data: ForceInput, soft: bool, m: int
) -> tuple[np.ndarray | None, bool, str]:
    """Solve the same two QPs by one direct sparse Clarabel call each (no modelling layer)."""
    n = len(data.points)
    nl = n * m
    nt = n if soft else 0
    nx = nl + nt
    S = np.kron(np.eye(n), np.ones((1, m)))
    R = np.zeros((nx, nx))
    R[:nl, :nl] = E.T @ E
    if soft:
        R[nl:, nl:] = np.eye(n) / float(data.length_scale) ** 2
    rows: list[np.ndarray] = [np.hstack([-np.eye(nl), np.zeros((nl, nt))])]
    rhs: list[np.ndarray] = [np.zeros(nl)]
    rows.append(np.hstack([-S, np.zeros((n, nt))]))
    rhs.append(np.full(n, -float(data.f_min)))
    fin = np.isfinite(data.f_max)
    if fin.any():
        rows.append(np.hstack([S[fin], np.zeros((int(fin.sum()), nt))]))
        rhs.append(np.asarray(data.f_max, dtype=float)[fin])
    lo_ok = np.isfinite(data.tau_lower)
    hi_ok = np.isfinite(data.tau_upper)
    if lo_ok.any():
        rows.append(np.hstack([-Tq[lo_ok], np.zeros((int(lo_ok.sum()), nt))]))
        rhs.append(-np.asarray(data.tau_lower, dtype=float)[lo_ok])
    if hi_ok.any():
        rows.append(np.hstack([Tq[hi_ok], np.zeros((int(hi_ok.sum()), nt))]))
        rhs.append(np.asarray(data.tau_upper, dtype=float)[hi_ok])
    if soft:
        gS = np.asarray(data.torsion_friction, dtype=float)[:, None] * S
        rows.append(np.hstack([-gS, np.eye(n)]))
        rows.append(np.hstack([-gS, -np.eye(n)]))
        rhs += [np.zeros(n), np.zeros(n)]
    Gin = np.vstack(rows)
    hin = np.concatenate(rhs)
    w = np.asarray(data.wrench, dtype=float)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    # balance: min ½ xᵀ(2R)x s.t. A x = −w, Gin x ≤ hin
    Ab = sparse.csc_matrix(np.vstack([A, Gin]))
    sol = clarabel.DefaultSolver(
        sparse.csc_matrix(np.triu(2.0 * R)), np.zeros(nx), Ab, np.concatenate([-w, hin]),
        [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(len(hin))], settings,
    ).solve()
    status = str(sol.status)
    if status in ("Solved", "AlmostSolved"):
        return np.asarray(sol.x), True, status
    P2 = 2.0 * (A.T @ A + NEAREST_REG * R)
    sol2 = clarabel.DefaultSolver(
        sparse.csc_matrix(np.triu(P2)), 2.0 * A.T @ w, sparse.csc_matrix(Gin), hin,
        [clarabel.NonnegativeConeT(len(hin))], settings,
    ).solve()
    status2 = str(sol2.status)
    ok2 = status2 in ("Solved", "AlmostSolved")
    return (np.asarray(sol2.x) if ok2 else None), False, f"{status}; nearest: {status2}"
