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
from typing import TYPE_CHECKING, Protocol

import numpy as np

from eegrasp.constants import RESIDUAL_TOL
from eegrasp.errors import InputError
from eegrasp.planner.choices import (
    CONTACT_METHODS,
    CONTACT_MODELS,
    CONTACT_POINTS,
    ContactMethod,
    ContactModel,
    ContactPoint,
    PlanStatus,
)
from eegrasp.planner.clearance import CLEARANCE, MIN_CLEARANCE, clearance_reason, penetrations
from eegrasp.planner.closure import metric
from eegrasp.planner.decompose import Decomposition, decompose_many
from eegrasp.planner.forces import ForceInput, ForceSolution, ForceSolver, torque_bounds
from eegrasp.planner.friction import check_friction_safety
from eegrasp.planner.motors import contact_jacobians, motor_targets, point_jacobians
from eegrasp.planner.pad_regions import pad_contact_regions, pad_workspaces
from eegrasp.planner.regions import (
    Region,
    contact_regions,
    first_contact_order,
    penetrating_links,
    shared_actuator_stops,
    validity_reason,
)
from eegrasp.planner.select import select_contacts
from eegrasp.planner.shared import candidate_values, consistent_regions, coupled_group, pad_consistent_regions
from eegrasp.planner.workspace import fingertip_workspaces, open_configuration

if TYPE_CHECKING:
    from eegrasp.hand.model import Finger, Hand
    from eegrasp.objects.superquadric import Superquadric

ETA_BOUNDS = {"pregrasp": (0.0, 1.0), "grasp": (-1.0, 1.0), "final": (0.0, 1.0)}
# Forces on the friction cone's boundary (the minimal-grip optimum, factor 1) slip the instant the
# object is let go: in MuJoCo object 01 then sinks 1.5 mm, finger_3's contact moves 14.5 mm onto its
# middle phalanx and the torques redistribute (docs/simulate.md). Planning with μ/1.25 (20 % of the
# friction in reserve) keeps the pad model's contacts where they were planned.
PAD_FRICTION_SAFETY = 1.25
MOTOR_KEYS = ("pregrasp", "grasp", "final", "torque")
PHASES = ("pregrasp", "grasp", "final")


@dataclass(frozen=True)
class PlanSettings:
    """Every knob of a plan; the defaults are the paper's experiment (Section VII).

    Validated at construction: a value outside its domain raises `InputError` (exit 2) naming the
    CLI option, so no planner ever sees an unknown contact method or a negative gap.
    """

    samples: int = 120  # samples per fingertip workspace
    gap: float = 0.003  # m: surface band (the virtual inner superquadric)
    cone_edges: int = 8  # friction pyramid edges
    seed: int = 0
    contact_method: ContactMethod = "exact"
    contact_model: ContactModel = "point"
    torsion_friction: float | None = None  # γ (m) for soft contacts; default: each finger's profile value
    require_force_closure: bool = False
    min_normal_force: float = 0.1  # N: f_n ≥ f_min keeps every finger in contact
    contact_point: ContactPoint = "pad"  # pad: first touch of the collision solids | frame: the paper's point
    clearance: float = CLEARANCE  # m, pad model: no link deeper than this inside the object at the pre-grasp
    friction_safety: float | None = None  # eq. 19 uses μ / this (≥ 1); None: PAD_FRICTION_SAFETY (pad), 1 (frame)

    def __post_init__(self) -> None:
        check_settings(self)

    @property
    def pad(self) -> bool:
        """True for the pad contact model (first touch of the fingers' collision geometry)."""
        return self.contact_point == "pad"

    @property
    def safety(self) -> float:
        """The friction safety factor in use: eq. 19's cones are those of μ / safety (γ / safety)."""
        if self.friction_safety is not None:
            return float(self.friction_safety)
        return PAD_FRICTION_SAFETY if self.pad else 1.0

    @property
    def soft(self) -> bool:
        """True for the soft-finger contact model (torsional friction about the normal)."""
        return self.contact_model == "soft"


@dataclass(frozen=True)
class PrimitiveColumn:
    """One column of P as the plan reports it."""

    id: str
    type: str
    fingers: tuple[str, ...]
    vector: np.ndarray  # (na,) actuator positions at 100 %


@dataclass(frozen=True)
class PlannedContact:
    """One chosen contact, with the force the finger applies there."""

    finger: str
    point: np.ndarray
    normal: np.ndarray  # unit, INTO the object
    friction: float
    torsion_friction: float
    force: np.ndarray
    torsion: float
    motors_at_contact: np.ndarray
    link: str = ""  # pad model: the touching link (the tip, or a phalanx that touches first); "" for frame


@dataclass(frozen=True, kw_only=True)
class PlanResult:
    """Everything the plan document reports, as arrays (`eegrasp.plan.Plan` turns it into JSON)."""

    status: PlanStatus
    reason: str | None
    warnings: tuple[str, ...]
    contacts: tuple[PlannedContact, ...]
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


class PrimitiveLike(Protocol):
    """What `primitive_columns` reads from a primitive (eegrasp.primitives.Primitive fits)."""

    @property
    def id(self) -> str: ...
    @property
    def type(self) -> str: ...
    @property
    def fingers(self) -> Sequence[str]: ...
    @property
    def vector(self) -> Sequence[float] | np.ndarray: ...


def primitive_columns(primitives: Sequence[PrimitiveLike], n_actuators: int, source: object = "--primitives"
                      ) -> tuple[PrimitiveColumn, ...]:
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


MAX_SAMPLES = 10_000  # per fingertip workspace: ~80× the paper's 120, still bounded time and memory
MAX_CONE_EDGES = 64


def check_settings(settings: PlanSettings) -> None:
    """Refuse (exit 2) settings outside their domain, before any file is read (runs at construction)."""
    if settings.contact_method not in CONTACT_METHODS:
        raise InputError.at("--contact-method", None, f"unknown method {settings.contact_method!r}",
                            "use exact or milp")
    if settings.contact_model not in CONTACT_MODELS:
        raise InputError.at("--contact-model", None, f"unknown model {settings.contact_model!r}",
                            "use point or soft")
    if settings.contact_point not in CONTACT_POINTS:
        raise InputError.at("--contact-point", None, f"unknown contact point {settings.contact_point!r}",
                            "use pad (first touch of the collision geometry) or frame (the paper's point)")
    if not (np.isfinite(settings.clearance) and settings.clearance >= MIN_CLEARANCE):
        raise InputError.at("--clearance", None, f"clearance {settings.clearance * 1e3:g} mm would reject the "
                            "fingers' own touching links (a touch is found to within 1e-05 mm of the surface)",
                            f"use a length ≥ {MIN_CLEARANCE * 1e3:g} mm (default {CLEARANCE * 1e3:g})")
    if not 2 <= settings.samples <= MAX_SAMPLES:
        raise InputError.at("--samples", None, f"{settings.samples} samples",
                            f"use 2 to {MAX_SAMPLES} (paper: 120)")
    if not 3 <= settings.cone_edges <= MAX_CONE_EDGES:
        raise InputError.at("--cone-edges", None, f"{settings.cone_edges} edges",
                            f"use 3 to {MAX_CONE_EDGES} (default 8)")
    if not 0 <= settings.seed < 2**63:
        raise InputError.at("--seed", None, f"seed {settings.seed}", "use an integer from 0 to 2**63 - 1")
    if not (np.isfinite(settings.gap) and settings.gap >= 0):
        raise InputError.at("--gap", None, f"gap {settings.gap}", "use a length ≥ 0 (paper: 3 mm)")
    if settings.torsion_friction is not None and not settings.torsion_friction >= 0:
        raise InputError.at("--torsion-friction", None, f"{settings.torsion_friction}", "use a length ≥ 0 (m)")
    check_friction_safety(settings.safety)


def check_hand(hand: Hand, settings: PlanSettings, source: object) -> None:
    """Refuse (exit 2) a hand without what the planner needs: stiffness, friction, opposing finger."""
    check_settings(settings)
    k = hand.data.stiffness
    if k is None or np.shape(k) != (hand.n_actuators,) or not np.all(np.asarray(k, float) > 0):
        raise InputError.at(source, "stiffness", "the planner needs one positive stiffness per actuator",
                            "set `stiffness:` (N·m/rad; N/m for a prismatic motor) on each entry of the profile's "
                            "`actuators:` or once under `defaults:` (`eegrasp init` writes a profile for a URDF)")
    if hand.opposing_finger is None:
        raise InputError.at(source, "opposing_finger", "the profile names no opposing finger",
                            "add `opposing_finger: thumb` (the finger every grasp must use)")
    for f in hand.fingers:
        if f.friction is None:
            raise InputError.at(source, f"fingers.{f.name}.friction", "no friction coefficient",
                                "set `friction: 0.5` on the finger or once under `defaults:` (every finger)")
        if not f.friction > 0:
            raise InputError.at(source, f"fingers.{f.name}.friction", f"friction {f.friction:g}: the planner needs "
                                "friction at the pads", "give a friction coefficient > 0 (rubber on steel: 0.5)")
        if f.force_limit is not None and f.force_limit < settings.min_normal_force:
            raise InputError.at(source, f"fingers.{f.name}.force_limit", f"force limit {f.force_limit:g} N is below "
                                f"the {settings.min_normal_force:g} N normal force that keeps a finger in contact",
                                f"give force_limit ≥ {settings.min_normal_force:g} N (the pad's safe normal force)")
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
    explain: bool = True  # False: a failed force problem skips the friction-needed bisection (pose search)

    def solver(self) -> ForceSolver:
        """The force-distribution solver for these settings (created once)."""
        if self._solver is None:
            self._solver = ForceSolver(cone_edges=self.settings.cone_edges, soft=self.settings.soft)
        return self._solver

    def plan(self, hand: Hand, obj: Superquadric, wrench: np.ndarray,
             primitives: Sequence[PrimitiveColumn]) -> PlanResult:
        """Run both phases for superquadric `obj` (palm frame) resisting the external `wrench`."""
        return _plan(self, hand, obj, np.asarray(wrench, dtype=float), tuple(primitives))


def plan_grasp(hand: Hand, obj: Superquadric, wrench: np.ndarray, primitives: Sequence[PrimitiveColumn],
               settings: PlanSettings | None = None) -> PlanResult:
    """One-shot planning (a fresh `Planner`); keep a `Planner` to reuse its solvers."""
    return Planner(settings or PlanSettings()).plan(hand, obj, wrench, primitives)


def _decompose_all(P: np.ndarray, motors: dict[str, np.ndarray]) -> dict[str, Decomposition]:
    """η of the pre-grasp, grasp (a delta: may be negative) and final motor vectors."""
    return dict(zip(PHASES, decompose_many(P, [motors[k] for k in PHASES], [ETA_BOUNDS[k] for k in PHASES]),
                    strict=True))


# ------------------------------------------------------------------ the pipeline's named steps
class _Clock:
    """Stage-end timestamps of one run (`_timing` turns them into per-stage milliseconds)."""

    def __init__(self) -> None:
        self.t = {"start": time.perf_counter()}

    def mark(self, stage: str) -> None:
        """Record the end of `stage` now."""
        self.t[stage] = time.perf_counter()

    def mark_missing(self, *stages: str) -> None:
        """Record stages an early exit skipped as ending now (zero duration)."""
        for name in stages:
            self.t.setdefault(name, time.perf_counter())


@dataclass(frozen=True)
class _Surface:
    """Pre-grasp step 1: the contact regions of every finger and their first-contact order."""

    regions: tuple[Region, ...]
    order: tuple[str, ...]


@dataclass(frozen=True)
class _Chosen:
    """Pre-grasp step 2: the contact fingers and the selected point of each (eq. 14)."""

    fingers: tuple[Finger, ...]
    points: np.ndarray  # (m, 3) palm frame
    normals: np.ndarray  # (m, 3) unit, into the object
    q_at: np.ndarray  # (m, na) actuator values reaching each point
    links: tuple[str, ...]  # the link carrying each contact (pad model: the touching link; frame: contact link)
    local: np.ndarray | None  # (m, 3) pad model: the touching point in that link's frame
    friction: tuple[float, ...]
    gamma: tuple[float, ...]  # torsional friction (0 for point contacts)
    holds: bool
    margin: float
    method: str


@dataclass(frozen=True)
class _Pregrasp:
    """Pre-grasp step 3: the pre-grasp motor vector, link poses there and penetrating links."""

    q: np.ndarray  # (na,)
    poses: np.ndarray  # (n_links, 4, 4)
    penetrating: tuple[tuple[str, float], ...]
    warnings: tuple[str, ...]
    violation: str | None = None  # pad model: the whole-hand rule's no_grasp reason


@dataclass(frozen=True)
class _Grasp:
    """Grasp phase: the force problem (eq. 19), its solution and the motor targets (eqs. 3–5)."""

    data: ForceInput
    forces: ForceSolution
    motors: dict[str, np.ndarray]
    warnings: tuple[str, ...]


def _surface(hand: Hand, sq: Superquadric, s: PlanSettings) -> tuple[float, _Surface]:
    """Fingertip workspaces, then contact regions: the first touch of each finger's collision geometry
    (pad model) or the exact first crossing of its planning frame (frame model); returns the split time."""
    if s.pad:
        ws, sweep = pad_workspaces(hand, s.samples, s.seed)
        t_ws = time.perf_counter()
        found = pad_contact_regions(hand, ws, sq, s.gap, sweep)
    else:
        ws = fingertip_workspaces(hand, s.samples, s.seed)
        t_ws = time.perf_counter()
        found = contact_regions(hand, ws, sq.radial_distance, s.gap)
    regions = shared_actuator_stops(hand, found)
    return t_ws, _Surface(regions, first_contact_order(regions))


def _choose(hand: Hand, sq: Superquadric, s: PlanSettings, regions: tuple[Region, ...]) -> _Chosen:
    """One point per non-empty region, maximising the Ferrari–Canny margin (eq. 14). Fingers sharing
    an actuator (eegrasp.planner.shared) are re-planned at each candidate value of it, so the chosen
    points are reachable by one motor vector; the best candidate is kept."""
    group = coupled_group(hand)
    if group is None:
        return _choose_in(hand, sq, s, regions)
    names = {f.name for f in group.fingers}
    best: _Chosen | None = None
    values = candidate_values(hand, group.shared)
    cands = (pad_consistent_regions(hand, group, values, sq, s.gap) if s.pad
             else consistent_regions(hand, group, values, sq.radial_distance, s.gap))
    for cand in cands:
        by_name = {r.finger: r for r in cand}
        trial = tuple(by_name[r.finger] if r.finger in names else r for r in regions)
        if validity_reason(trial, hand.opposing_finger) is not None:  # type: ignore[arg-type]  # check_hand
            continue
        c = _choose_in(hand, sq, s, trial)
        if best is None or (c.holds, c.margin, len(c.fingers)) > (best.holds, best.margin, len(best.fingers)):
            best = c
    return best if best is not None else _choose_in(hand, sq, s, regions)


def _choose_in(hand: Hand, sq: Superquadric, s: PlanSettings, regions: tuple[Region, ...]) -> _Chosen:
    """One point per non-empty region of `regions`, maximising the Ferrari–Canny margin (eq. 14)."""
    fingers = {f.name: f for f in hand.fingers}
    chosen = [r for r in regions if not r.empty]
    cf = tuple(fingers[r.finger] for r in chosen)
    normals_in = [-np.asarray(sq.normals(r.points), dtype=float) for r in chosen]
    mu = tuple(float(f.friction) for f in cf)  # type: ignore[arg-type]  # check_hand: friction is set
    gamma = tuple(float(s.torsion_friction if s.torsion_friction is not None else (f.torsion_friction or 0.0))
                  if s.soft else 0.0 for f in cf)
    sel = select_contacts([r.points for r in chosen], normals_in, list(mu), sq.center, float(sq.max_semi_axis),
                          s.cone_edges, model=s.contact_model, gamma=list(gamma) if s.soft else None,
                          method=s.contact_method)
    return _Chosen(
        fingers=cf,
        points=np.array([r.points[i] for r, i in zip(chosen, sel.indices, strict=True)]),
        normals=np.array([n[i] for n, i in zip(normals_in, sel.indices, strict=True)]),
        q_at=np.array([r.qa[i] for r, i in zip(chosen, sel.indices, strict=True)]),
        links=tuple(r.links[i] if r.links else f.contact_link for r, i, f in zip(chosen, sel.indices, cf, strict=True)),
        local=(np.array([r.local_points[i] for r, i in zip(chosen, sel.indices, strict=True)])  # type: ignore[index]
               if s.pad else None),
        friction=mu, gamma=gamma, holds=sel.holds, margin=sel.margin, method=sel.method,
    )


def _pregrasp(hand: Hand, sq: Superquadric, s: PlanSettings, q_open: np.ndarray, c: _Chosen) -> _Pregrasp:
    """Each contact finger's actuators at its chosen point, the rest open; warn on shared actuators,
    a grasp not in force closure and links that penetrate the object there."""
    warnings: list[str] = []
    q_pre = q_open.copy()
    span = np.asarray(hand.actuator_upper, float) - np.asarray(hand.actuator_lower, float)
    assigned = np.zeros(len(q_pre), dtype=bool)  # actuators an earlier contact finger has set
    for f, q in zip(c.fingers, c.q_at, strict=True):
        ids = np.asarray(f.actuator_ids, dtype=int)
        if np.any(assigned[ids] & (np.abs(q_pre[ids] - q[ids]) > 1e-6 * span[ids])):
            warnings.append(f"{f.name} shares an actuator with another contact finger: its first value is kept")
            continue
        q_pre[ids] = q[ids]
        assigned[ids] = True
    if not c.holds:
        warnings.append("not in force closure: nearest combination kept"
                        + (" (two point contacts cannot resist torque about the line through them)"
                           if len(c.fingers) == 2 and not s.soft else ""))
    qj = hand.joint_positions(q_pre[None, :])
    poses = np.asarray(hand.fk_joints(qj), dtype=float)[0]
    if s.pad:
        pen = tuple(penetrations(hand, poses, sq, s.clearance))
        warnings += [f"{f.name} touches first with {link}, not its tip {f.tip}: the contact is modelled on that link"
                     for f, link in zip(c.fingers, c.links, strict=True) if link != f.tip]
        return _Pregrasp(q_pre, poses, pen, tuple(warnings), clearance_reason(list(pen), s.clearance))
    exclude = {f.tip for f in c.fingers} | {f.contact_link for f in c.fingers}
    pen = tuple(penetrating_links(hand, q_pre, sq.radial_distance, s.gap, exclude, poses))
    for link, depth in pen:
        warnings.append(f"link {link} penetrates the object by {depth * 1e3:.1f} mm at the pre-grasp configuration")
    return _Pregrasp(q_pre, poses, pen, tuple(warnings))


def _force_input(hand: Hand, sq: Superquadric, s: PlanSettings, wrench: np.ndarray, c: _Chosen,
                 pre: _Pregrasp) -> ForceInput:
    """The force-distribution problem (eq. 19) with J·T at the pre-grasp configuration, at the contacts
    (pad model: the touching points of the touching links)."""
    T = np.asarray(hand.transmission(pre.q[None, :]), dtype=float)[0]
    if c.local is not None:
        _, Jq = point_jacobians(hand, pre.poses, list(c.links), c.local)
    else:
        _, Jq = contact_jacobians(hand, pre.poses, list(c.fingers))
    J = Jq @ T  # ∂p/∂q_a through the couplings: τ_a = Tᵀ Jᵀ f (eqs. 3, 4)
    k = np.asarray(hand.data.stiffness, dtype=float)
    lower, upper = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    tl = hand.data.torque_limit
    tau_lo, tau_hi = torque_bounds(pre.q, k, lower, upper, None if tl is None else np.asarray(tl, float))
    fmax = np.array([np.inf if f.force_limit is None else float(f.force_limit) for f in c.fingers])
    sf = s.safety  # the forces stay inside the cones of μ / sf (and γ / sf): a friction margin
    return ForceInput(c.points, c.normals, np.array(c.friction) / sf, np.array(c.gamma) / sf,
                      np.asarray(sq.center, float),
                      wrench, J, tau_lo, tau_hi, s.min_normal_force, fmax, float(sq.max_semi_axis))


def _grasp(pl: Planner, hand: Hand, data: ForceInput, q_pre: np.ndarray, clock: _Clock) -> _Grasp:
    """Solve the forces, then the motor targets that apply them through the stiffness (eqs. 3–5)."""
    fs: ForceSolution = pl.solver().solve(data)
    clock.mark("forces")
    k = np.asarray(hand.data.stiffness, dtype=float)
    lower, upper = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    mt = motor_targets(q_pre, fs.actuator_torque, k, lower, upper)
    clipped = mt.clipped > RESIDUAL_TOL
    warnings = (f"motor targets clipped to their limits by up to {mt.clipped:.3g} rad",) if clipped else ()
    motors = {"pregrasp": q_pre, "grasp": mt.final - q_pre, "final": mt.final, "torque": mt.torque}
    clock.mark("motors")
    return _Grasp(data, fs, motors, warnings)


def _infeasible_reason(pl: Planner, s: PlanSettings, g: _Grasp, c: _Chosen) -> str:
    """Why no admissible forces balance the load, with the friction that would (when friction is it)."""
    why = (f"no admissible contact forces balance the load: residual {g.forces.residual:.3g} "
           f"(friction cones, f_n ≥ {s.min_normal_force:g} N, torque and headroom limits)")
    need = friction_needed(pl.solver(), g.data) if pl.explain else None
    if not pl.explain:
        return why
    if need is not None:
        need *= s.safety  # the problem used μ / safety
        return why + f"; these contacts would need friction μ ≥ {need:.3g} (given: {min(c.friction):g})"
    if len(c.fingers) == 2 and not s.soft:
        return why + ("; more friction alone would not help: two point contacts cannot resist the load's moment"
                      " about the line through them (try --contact-model soft)")
    return why + "; more friction alone would not help (torque or headroom limits)"


def _contacts(c: _Chosen, fs: ForceSolution) -> tuple[PlannedContact, ...]:
    """The chosen contacts with the forces the fingers apply there."""
    return tuple(
        PlannedContact(f.name, c.points[i], c.normals[i], c.friction[i], c.gamma[i], fs.forces[i],
                       float(fs.torsion[i]), c.q_at[i], c.links[i] if c.local is not None else "")
        for i, f in enumerate(c.fingers))


@dataclass(frozen=True)
class _Run:
    """What every answer of one run shares: inputs, regions, the clock and the warnings so far."""

    settings: PlanSettings
    prims: tuple[PrimitiveColumn, ...]
    P: np.ndarray
    wrench: np.ndarray
    surface: _Surface
    clock: _Clock
    warnings: list[str]


def _finish(run: _Run, *, status: PlanStatus, reason: str | None, motors: dict[str, np.ndarray],
            contacts: tuple[PlannedContact, ...] = (), holds: bool = False, margin: float = 0.0,
            method: str = "none", residual: float = 0.0,
            penetrating: tuple[tuple[str, float], ...] = ()) -> PlanResult:
    """Decompose the motor vectors on the primitives and assemble the result (by keyword)."""
    run.clock.mark_missing("selection", "forces", "motors")
    decs = _decompose_all(run.P, motors)
    run.clock.mark("decomposition")
    if decs["final"].residual > RESIDUAL_TOL:
        run.warnings.append(f"the primitives do not reproduce the final motors (residual {decs['final'].residual:.3g})")
    s = run.settings
    return PlanResult(
        status=status, reason=reason, warnings=tuple(run.warnings), contacts=contacts, holds=holds,
        margin=margin, metric=metric(s.contact_model, s.cone_edges), selection_method=method,
        equilibrium_residual=residual, motors=motors, primitives=run.prims, decompositions=decs,
        regions=run.surface.regions, first_contact_order=run.surface.order, penetrating=penetrating,
        wrench=run.wrench, timing_ms=_timing(run.clock.t),
    )


def _plan(pl: Planner, hand: Hand, sq: Superquadric, wrench: np.ndarray,
          prims: tuple[PrimitiveColumn, ...]) -> PlanResult:
    """The pipeline: named steps, every stage timed, every early exit a `no_grasp` answer."""
    s = pl.settings
    clock = _Clock()
    na = hand.n_actuators
    P = np.column_stack([p.vector for p in prims]) if prims else np.zeros((na, 0))
    q_open = open_configuration(hand)
    t_ws, surface = _surface(hand, sq, s)
    clock.t["workspaces"] = t_ws
    clock.mark("regions")
    run = _Run(s, prims, P, wrench, surface, clock, [])
    idle = {"pregrasp": q_open.copy(), "grasp": np.zeros(na), "final": q_open.copy(), "torque": np.zeros(na)}
    reason = validity_reason(surface.regions, hand.opposing_finger)  # type: ignore[arg-type]  # check_hand
    if reason is not None:
        return _finish(run, status="no_grasp", reason=reason, motors=idle)

    chosen = _choose(hand, sq, s, surface.regions)
    clock.mark("selection")
    pre = _pregrasp(hand, sq, s, q_open, chosen)
    run.warnings.extend(pre.warnings)
    if pre.violation is not None:  # the whole hand against the object (pad model): no link inside
        return _finish(run, status="no_grasp", reason=pre.violation, motors=idle, holds=chosen.holds,
                       margin=chosen.margin, method=chosen.method, penetrating=pre.penetrating)
    g = _grasp(pl, hand, _force_input(hand, sq, s, wrench, chosen, pre), pre.q, clock)
    run.warnings.extend(g.warnings)
    fs = g.forces
    if not fs.feasible:
        return _finish(run, status="no_grasp", reason=_infeasible_reason(pl, s, g, chosen), motors=idle,
                       holds=chosen.holds, margin=chosen.margin, method=chosen.method, residual=fs.residual,
                       penetrating=pre.penetrating)
    if s.require_force_closure and not chosen.holds:
        return _finish(run, status="no_grasp", reason="the contacts are not in force closure (--require-force-closure)",
                       motors=idle, method=chosen.method, residual=fs.residual, penetrating=pre.penetrating)
    return _finish(run, status="ok", reason=None, motors=g.motors, contacts=_contacts(chosen, fs), holds=chosen.holds,
                   margin=chosen.margin, method=chosen.method, residual=fs.residual, penetrating=pre.penetrating)


def friction_needed(solver: ForceSolver, data: ForceInput, top: float = 2.0, steps: int = 12) -> float | None:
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
