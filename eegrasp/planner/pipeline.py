"""The two-phase planner (paper Section VI) chained as pure functions: pre-grasp, then grasp.

Pre-grasp: fingertip workspaces → contact regions (exact first crossings) → validity rules →
contact selection maximising the Ferrari–Canny margin. Grasp: force distribution (eq. 19) → motor
targets (eqs. 3–5) → primitive decomposition (eq. 18) of the pre-grasp, grasp and final vectors.

Status (planner.md §4): `no_grasp` when the validity rules fail, when no admissible forces balance
the load, or — with `require_force_closure` — when the contacts are not in force closure; `ok`
otherwise, with `holds` saying whether the grasp is also in force closure.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from eegrasp.errors import InputError
from eegrasp.planner.closure import metric
from eegrasp.planner.decompose import Decomposition, decompose_many
from eegrasp.planner.forces import ForceInput, ForceSolution, ForceSolver, torque_bounds
from eegrasp.planner.motors import contact_jacobians, motor_targets
from eegrasp.planner.regions import (
    Region,
    contact_regions,
    first_contact_order,
    penetrating_links,
    shared_actuator_stops,
    validity_reason,
)
from eegrasp.planner.select import select_contacts
from eegrasp.planner.workspace import fingertip_workspaces, open_configuration

CONTACT_METHODS = ("exact", "milp")
CONTACT_MODELS = ("point", "soft")
ETA_BOUNDS = {"pregrasp": (0.0, 1.0), "grasp": (-1.0, 1.0), "final": (0.0, 1.0)}


@dataclass(frozen=True)
class PlanSettings:
    """Every knob of a plan; the defaults are the paper's experiment (Section VII)."""

    samples: int = 120  # samples per fingertip workspace
    gap: float = 0.003  # m: surface band (the virtual inner superquadric)
    cone_edges: int = 8  # friction pyramid edges
    seed: int = 0
    contact_method: str = "exact"  # exact | milp
    contact_model: str = "point"  # point | soft
    torsion_friction: float | None = None  # γ (m) for soft contacts; default: each finger's profile value
    require_force_closure: bool = False
    min_normal_force: float = 0.1  # N: f_n ≥ f_min keeps every finger in contact


@dataclass(frozen=True)
class PrimitiveColumn:
    """One column of P as the plan reports it."""

    id: str
    type: str
    fingers: tuple[str, ...]
    vector: np.ndarray  # (na,) actuator positions at 100 %


@dataclass(frozen=True)
class Contact:
    """One chosen contact, with the force the finger applies there."""

    finger: str
    point: np.ndarray
    normal: np.ndarray  # unit, INTO the object
    friction: float
    torsion_friction: float
    force: np.ndarray
    torsion: float
    motors_at_contact: np.ndarray


@dataclass(frozen=True)
class PlanResult:
    """Everything the plan document reports, as arrays (plan.py turns it into JSON)."""

    status: str
    reason: str | None
    warnings: tuple[str, ...]
    contacts: tuple[Contact, ...]
    holds: bool
    margin: float
    metric: str
    selection_method: str
    equilibrium_residual: float
    motors: dict[str, np.ndarray]  # pregrasp, grasp, final, torque
    primitives: tuple[PrimitiveColumn, ...]
    decompositions: dict[str, Decomposition]  # pregrasp, grasp, final
    regions: tuple[Region, ...]
    first_contact_order: tuple[str, ...]
    penetrating: tuple[tuple[str, float], ...]
    wrench: np.ndarray
    timing_ms: dict[str, float]


def primitive_columns(primitives: Sequence[Any], n_actuators: int, source: object = "--primitives") -> tuple[
        PrimitiveColumn, ...]:
    """Validate primitive-like objects (id, type, fingers, vector) against the hand's actuators."""
    cols = []
    for p in primitives:
        v = np.asarray(p.vector, dtype=float).reshape(-1)
        if v.shape != (n_actuators,) or not np.all(np.isfinite(v)):
            raise InputError.at(source, f"primitive {p.id}",
                                f"vector has {v.size} finite values, the hand has {n_actuators} actuators",
                                "extract the primitives from this hand (eegrasp extract PROFILE)")
        cols.append(PrimitiveColumn(str(p.id), str(p.type), tuple(str(f) for f in p.fingers), v))
    return tuple(cols)


def check_settings(settings: PlanSettings) -> None:
    """Refuse (exit 2) settings outside their domain, before any file is read."""
    if settings.contact_method not in CONTACT_METHODS:
        raise InputError.at("--contact-method", None, f"unknown method {settings.contact_method!r}",
                            "use exact or milp")
    if settings.contact_model not in CONTACT_MODELS:
        raise InputError.at("--contact-model", None, f"unknown model {settings.contact_model!r}",
                            "use point or soft")
    if settings.samples < 2:
        raise InputError.at("--samples", None, f"{settings.samples} samples", "use at least 2 (paper: 120)")
    if settings.cone_edges < 3:
        raise InputError.at("--cone-edges", None, f"{settings.cone_edges} edges", "use at least 3 (default 8)")
    if not (np.isfinite(settings.gap) and settings.gap >= 0):
        raise InputError.at("--gap", None, f"gap {settings.gap}", "use a length ≥ 0 (paper: 3 mm)")
    if settings.torsion_friction is not None and not settings.torsion_friction >= 0:
        raise InputError.at("--torsion-friction", None, f"{settings.torsion_friction}", "use a length ≥ 0 (m)")


def check_hand(hand: Any, settings: PlanSettings, source: object) -> None:
    """Refuse (exit 2) a hand without what the planner needs: stiffness, friction, opposing finger."""
    check_settings(settings)
    k = hand.data.stiffness
    if k is None or np.shape(k) != (hand.n_actuators,) or not np.all(np.asarray(k, float) > 0):
        raise InputError.at(source, "stiffness", "the planner needs one positive stiffness per actuator",
                            "add `stiffness: [...]` (N·m/rad, one per motor) to the profile")
    if hand.opposing_finger is None:
        raise InputError.at(source, "opposing_finger", "the profile names no opposing finger",
                            "add `opposing_finger: thumb` (the finger every grasp must use)")
    for f in hand.fingers:
        if f.friction is None or not f.friction > 0:
            raise InputError.at(source, f"fingers.{f.name}.friction", "no friction coefficient",
                                "add `friction: 0.5` (for every finger, or once for the hand)")
        if settings.contact_model == "soft" and settings.torsion_friction is None and not (
                f.torsion_friction is not None and f.torsion_friction >= 0):
            raise InputError.at(source, f"fingers.{f.name}.torsion_friction",
                                "the soft-finger model needs a torsional friction coefficient",
                                "add `torsion_friction:` (m) to the profile or pass --torsion-friction")


@dataclass
class Planner:
    """Plans grasps, keeping the force solvers built across calls (solvers are built once)."""

    settings: PlanSettings = field(default_factory=PlanSettings)
    _solver: ForceSolver | None = None

    def solver(self) -> ForceSolver:
        """The force-distribution solver for these settings (created once)."""
        if self._solver is None:
            self._solver = ForceSolver(cone_edges=self.settings.cone_edges,
                                       soft=self.settings.contact_model == "soft")
        return self._solver

    def plan(self, hand: Any, obj: Any, wrench: np.ndarray, primitives: Sequence[PrimitiveColumn]) -> PlanResult:
        """Run both phases for superquadric `obj` (palm frame) resisting the external `wrench`."""
        return _plan(self, hand, obj, np.asarray(wrench, dtype=float), tuple(primitives))


def plan_grasp(hand: Any, obj: Any, wrench: np.ndarray, primitives: Sequence[PrimitiveColumn],
               settings: PlanSettings | None = None) -> PlanResult:
    """One-shot planning (a fresh `Planner`); keep a `Planner` to reuse its solvers."""
    return Planner(settings or PlanSettings()).plan(hand, obj, wrench, primitives)


def _decompose_all(P: np.ndarray, motors: dict[str, np.ndarray]) -> dict[str, Decomposition]:
    """η of the pre-grasp, grasp (a delta: may be negative) and final motor vectors."""
    keys = ("pregrasp", "grasp", "final")
    return dict(zip(keys, decompose_many(P, [motors[k] for k in keys], [ETA_BOUNDS[k] for k in keys]), strict=True))


def _plan(pl: Planner, hand: Any, sq: Any, wrench: np.ndarray, prims: tuple[PrimitiveColumn, ...]) -> PlanResult:
    """The pipeline body: every stage timed, every early exit a `no_grasp` answer."""
    s = pl.settings
    t = {"start": time.perf_counter()}
    na = hand.n_actuators
    P = np.column_stack([p.vector for p in prims]) if prims else np.zeros((na, 0))
    q_open = open_configuration(hand)
    warnings: list[str] = []

    ws = fingertip_workspaces(hand, s.samples, s.seed)
    t["workspaces"] = time.perf_counter()
    regions = shared_actuator_stops(hand, contact_regions(hand, ws, sq.radial_distance, s.gap))
    order = first_contact_order(regions)
    t["regions"] = time.perf_counter()

    def finish(status: str, reason: str | None, contacts: tuple[Contact, ...], holds: bool, margin: float,
               method: str, residual: float, motors: dict[str, np.ndarray], penetrating: tuple = ()) -> PlanResult:
        for name in ("selection", "forces", "motors"):
            t.setdefault(name, time.perf_counter())
        decs = _decompose_all(P, motors)
        t["decomposition"] = time.perf_counter()
        if decs["final"].residual > 1e-9:
            warnings.append(f"the primitives do not reproduce the final motors (residual {decs['final'].residual:.3g})")
        text = metric(s.contact_model, s.cone_edges)
        return PlanResult(status, reason, tuple(warnings), contacts, holds, margin, text, method, residual,
                          motors, prims, decs, regions, order, penetrating, wrench, _timing(t))

    idle = {"pregrasp": q_open.copy(), "grasp": np.zeros(na), "final": q_open.copy(), "torque": np.zeros(na)}
    reason = validity_reason(regions, hand.opposing_finger)
    if reason is not None:
        return finish("no_grasp", reason, (), False, 0.0, "none", 0.0, idle)

    fingers = {f.name: f for f in hand.fingers}
    chosen = [r for r in regions if not r.empty]
    cf = [fingers[r.finger] for r in chosen]
    normals_in = [-np.asarray(sq.normals(r.points), dtype=float) for r in chosen]
    mu = [float(f.friction) for f in cf]
    soft = s.contact_model == "soft"
    gamma = [float(s.torsion_friction if s.torsion_friction is not None else (f.torsion_friction or 0.0))
             if soft else 0.0 for f in cf]
    rho = float(sq.max_semi_axis)
    sel = select_contacts([r.points for r in chosen], normals_in, mu, sq.center, rho, s.cone_edges,
                          model=s.contact_model, gamma=gamma if soft else None, method=s.contact_method)
    t["selection"] = time.perf_counter()
    pts = np.array([r.points[i] for r, i in zip(chosen, sel.indices, strict=True)])
    nin = np.array([n[i] for n, i in zip(normals_in, sel.indices, strict=True)])
    q_at = np.array([r.qa[i] for r, i in zip(chosen, sel.indices, strict=True)])
    q_pre = q_open.copy()
    span = np.asarray(hand.actuator_upper, float) - np.asarray(hand.actuator_lower, float)
    for f, q in zip(cf, q_at, strict=True):
        ids = list(f.actuator_ids)
        moved = np.any(np.abs(q_pre[ids] - q_open[ids]) > 1e-12)
        if moved and np.any(np.abs(q_pre[ids] - q[ids]) > 1e-6 * span[ids]):
            warnings.append(f"{f.name} shares an actuator with another contact finger: its first value is kept")
            continue
        q_pre[ids] = q[ids]
    if not sel.holds:
        warnings.append("not in force closure: nearest combination kept"
                        + (" (two point contacts cannot resist torque about the line through them)"
                           if len(chosen) == 2 and not soft else ""))
    qj = hand.joint_positions(q_pre[None, :])
    exclude = {f.tip for f in cf} | {f.contact_link for f in cf}
    poses = np.asarray(hand.fk_joints(qj), dtype=float)[0]
    pen = tuple(penetrating_links(hand, q_pre, sq.radial_distance, s.gap, exclude, poses))
    for link, depth in pen:
        warnings.append(f"link {link} penetrates the object by {depth * 1e3:.1f} mm at the pre-grasp configuration")

    # grasp phase: forces (eq. 19) with J·T at the pre-grasp configuration
    T = np.asarray(hand.transmission(q_pre[None, :]), dtype=float)[0]
    _, Jq = contact_jacobians(hand, poses, cf)
    J = Jq @ T  # ∂p/∂q_a through the couplings: τ_a = Tᵀ Jᵀ f (eqs. 3, 4)
    k = np.asarray(hand.data.stiffness, dtype=float)
    lower, upper = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    tl = hand.data.torque_limit
    tau_lo, tau_hi = torque_bounds(q_pre, k, lower, upper, None if tl is None else np.asarray(tl, float))
    fmax = np.array([np.inf if f.force_limit is None else float(f.force_limit) for f in cf])
    data = ForceInput(pts, nin, np.array(mu), np.array(gamma), np.asarray(sq.center, float), wrench, J,
                      tau_lo, tau_hi, s.min_normal_force, fmax, rho)
    fs: ForceSolution = pl.solver().solve(data)
    t["forces"] = time.perf_counter()
    mt = motor_targets(q_pre, fs.actuator_torque, k, lower, upper)
    if mt.clipped > 1e-9:
        warnings.append(f"motor targets clipped to their limits by up to {mt.clipped:.3g} rad")
    motors = {"pregrasp": q_pre, "grasp": mt.final - q_pre, "final": mt.final, "torque": mt.torque}
    t["motors"] = time.perf_counter()
    contacts = tuple(
        Contact(f.name, pts[i], nin[i], mu[i], gamma[i], fs.forces[i], float(fs.torsion[i]), q_at[i])
        for i, f in enumerate(cf))
    if not fs.feasible:
        why = (f"no admissible contact forces balance the load: residual {fs.residual:.3g} "
               f"(friction cones, f_n ≥ {s.min_normal_force:g} N, torque and headroom limits)")
        need = friction_needed(pl.solver(), data)
        if need is not None:
            why += f"; these contacts would need friction μ ≥ {need:.3g} (profile: {min(mu):g})"
        else:
            why += ("; more friction alone would not help: two point contacts cannot resist the load's moment"
                    " about the line through them (try --contact-model soft)" if len(cf) == 2 and not soft
                    else "; more friction alone would not help (torque or headroom limits)")
        return finish("no_grasp", why, (), sel.holds, sel.margin, sel.method, fs.residual, idle, pen)
    if s.require_force_closure and not sel.holds:
        return finish("no_grasp", "the contacts are not in force closure (--require-force-closure)", (),
                      False, 0.0, sel.method, fs.residual, idle, pen)
    return finish("ok", None, contacts, sel.holds, sel.margin, sel.method, fs.residual, motors, pen)


def friction_needed(solver: Any, data: ForceInput, top: float = 2.0, steps: int = 12) -> float | None:
    """Smallest common scale of the contacts' μ (reported as the lowest μ) that makes eq. 19 feasible.

    Bisection on the friction scale with the same solver; None when even `top`·max(μ) fails, i.e.
    friction is not what keeps the load from being balanced. Runs only when a plan fails.
    """
    import dataclasses

    base = np.asarray(data.friction, dtype=float)
    if base.size == 0 or base.min() <= 0:
        return None
    hi = top / float(base.min())
    if not solver.solve(dataclasses.replace(data, friction=base * hi)).feasible:
        return None
    lo = 1.0
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if solver.solve(dataclasses.replace(data, friction=base * mid)).feasible:
            hi = mid
        else:
            lo = mid
    return float(base.min() * hi)


def _timing(t: dict[str, float]) -> dict[str, float]:
    """Per-stage wall times (ms) from the stage-end timestamps, plus the two phases and the total."""
    names = ("workspaces", "regions", "selection", "forces", "motors", "decomposition")
    out: dict[str, float] = {}
    prev = t["start"]
    for n in names:
        out[n] = (t[n] - prev) * 1e3
        prev = t[n]
    out["pregrasp"] = out["workspaces"] + out["regions"] + out["selection"]
    out["grasp"] = out["forces"] + out["motors"] + out["decomposition"]
    out["total"] = (t["decomposition"] - t["start"]) * 1e3
    return out
