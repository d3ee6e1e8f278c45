"""Scenes from documents: a hand alone, a plan, a simulation report (the plan plus what happened)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np

from eegrasp.show.documents import ShowPlan, ShowSim, sub
from eegrasp.show.handgeom import clamp_open, hand_geometry
from eegrasp.show.scene import (
    AXIS_COLOURS,
    COLOURS,
    SWEEP_COLOURS,
    Arrows,
    Item,
    Mesh,
    Points,
    Polyline,
    Scene,
    bounds,
)

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.jsonio import JsonObject

HAND_STROKES = (0.0, 0.25, 0.5, 0.75, 1.0)  # postures of a hand alone: fraction of every actuator's stroke


def superquadric_surface(a: np.ndarray, eps: np.ndarray, position: np.ndarray, rotation: np.ndarray) -> Mesh:
    """The object's surface (eq. 8, the simulator's mesh at a finer grid) in the palm frame."""
    from eegrasp.sim.sqmesh import superquadric_mesh

    v, f = superquadric_mesh(a, eps, n_eta=32, n_omega=64)
    return Mesh("object", "object", v @ np.asarray(rotation).T + position, f, COLOURS["object"])


def nice_step(x: float) -> float:
    """The 1-2-5 number nearest above x (legend units)."""
    if x <= 0:
        return 1.0
    k = math.floor(math.log10(x))
    for m in (1.0, 2.0, 5.0, 10.0):
        if m * 10**k >= x * 0.999:
            return m * 10**k
    return 10.0 ** (k + 1)


def pyramid(apex: np.ndarray, edges: np.ndarray, height: float) -> tuple[np.ndarray, np.ndarray]:
    """A closed pyramid: apex, base corners apex − height·edge_j (opening away from the object)."""
    m = len(edges)
    v = np.vstack([apex, apex - height * edges])
    sides = [[0, 1 + (j + 1) % m, 1 + j] for j in range(m)]
    base = [[1, 1 + j, 1 + j + 1] for j in range(1, m - 1)]
    return v, np.asarray(sides + base, np.int64)


def contact_items(plan: ShowPlan, length: float) -> tuple[list[Item], str]:
    """Contacts, inward normals, the friction pyramids used (the planner's own edges) and forces."""
    from eegrasp.planner.closure import cone_edges

    contacts = plan.plan.contacts
    if not contacts:
        return [], ""
    P = np.asarray([c.point for c in contacts])
    N = np.asarray([c.normal for c in contacts])
    F = np.asarray([c.force for c in contacts])
    names = tuple(c.finger for c in contacts)
    items: list[Item] = [Points("contacts", "contacts", P, COLOURS["contacts"], 0.1 * length, names),
                         Arrows("normals", "inward normals", P, P + 0.8 * length * N, COLOURS["normals"],
                                0.012 * length, names)]
    edges = cone_edges(N, np.asarray([c.friction for c in contacts]), plan.plan.settings.cone_edges)
    for c, e in zip(contacts, edges, strict=True):
        v, f = pyramid(c.point, e, 0.7 * length)
        items.append(Mesh("cones", f"friction pyramid {c.finger}", v, f, COLOURS["cones"]))
    fmax = float(np.linalg.norm(F, axis=1).max())
    per_newton = nice_step(fmax) if fmax > 0 else 1.0  # N drawn `length` metres long
    tails = P - F * (length / per_newton)
    labels = tuple(f"{c.finger}: {np.linalg.norm(c.force):.3g} N" for c in contacts)
    items.append(Arrows("forces", "contact forces", tails, P, COLOURS["forces"], 0.03 * length, labels))
    return items, f"force arrows: {length * 1e3:.0f} mm = {per_newton:g} N"


def sweep_items(hand: Hand, samples: int, seed: int) -> list[Item]:
    """Each finger's sampled planning-point workspace (eqs. 10, 11) with the plan's samples and seed."""
    from eegrasp.planner.workspace import fingertip_workspaces

    items: list[Item] = []
    for k, ws in enumerate(fingertip_workspaces(hand, samples, seed)):
        rgba = SWEEP_COLOURS[k % len(SWEEP_COLOURS)]
        if len(ws.actuator_ids) == 1:
            items.append(Polyline("sweeps", f"sweep {ws.finger}", ws.points, rgba, 0.0008))
        else:
            items.append(Points("sweeps", f"sweep {ws.finger}", ws.points, rgba, 0.001))
    return items


def crossing_items(plan: ShowPlan, size: float) -> list[Item]:
    """Every region's crossing points (where each sweep enters the surface band)."""
    pts = [p for p in plan.crossings.values() if len(p)]
    if not pts:
        return []
    labels = tuple(f for f, p in plan.crossings.items() for _ in range(len(p)))
    return [Points("crossings", "surface crossings", np.vstack(pts), COLOURS["crossings"], size, labels)]


def palm_axes(length: float) -> list[Item]:
    """The palm frame (the hand's root frame): x red, y green, z blue."""
    o = np.zeros((1, 3))
    return [Arrows("palm", f"palm {ax}", o, np.eye(3)[i:i + 1] * length, AXIS_COLOURS[i], 0.02 * length, (ax,))
            for i, ax in enumerate("xyz")]


def _fmt(v: Any) -> str:
    """Motor vector as a short list."""
    return "[" + ", ".join(f"{float(x):.3f}" for x in v) + "]"


def plan_text(show: ShowPlan) -> list[str]:
    """Status, ε and its metric, primitives with η, motor references: what a plan says about itself."""
    plan = show.plan
    fc = plan.force_closure
    lines = [f"status: {plan.status}" + (f" ({plan.reason})" if plan.reason else ""), *search_lines(show.extras),
             f"force closure: {fc.holds}, ε = {fc.margin:.4g}", f"metric: {fc.metric.split(':')[0][:80]}"]
    for c in plan.contacts:
        fn = float(np.dot(c.force, c.normal))
        lines.append(f"contact {c.finger}: |f| = {np.linalg.norm(c.force):.3g} N, f_n = {fn:.3g} N, μ = {c.friction:g}")
    for phase in ("pregrasp", "grasp", "final"):
        etas = getattr(plan.primitives, phase)
        if etas:
            lines.append(f"primitives {phase}: " + ", ".join(f"{e.id} η={e.eta:.3f}" for e in etas))
    lines.append("motors: " + ", ".join(plan.hand.motors))
    m = plan.motors
    lines += [f"  pregrasp (rad): {_fmt(m.pregrasp)}", f"  final (rad): {_fmt(m.final)}",
              f"  torque (N·m): {_fmt(m.torque)}"]
    lines += [f"warning: {w[:160]}" for w in plan.warnings[:6]]
    return lines


def focus(surface: np.ndarray, plan: ShowPlan, hand: np.ndarray | None) -> tuple[np.ndarray, float]:
    """Frame the grasp: the object and the hand geometry within 1.6 semi-axes of its centre."""
    pts = [surface]
    if hand is not None and len(hand):
        o = plan.plan.object
        near = np.linalg.norm(hand - o.position, axis=1) < 1.6 * float(np.max(o.a))
        pts.append(hand[near])
    return bounds(pts)


def search_lines(d: JsonObject) -> list[str]:
    """A search result's own record: rank, robust ranking figures, the MuJoCo verdict when validated."""
    s, sim = sub(d, "search"), sub(d, "simulation")
    out = []
    if s:
        rob = sub(s, "robust")
        out.append(f"search rank {s.get('rank')}, candidate {s.get('candidate')}")
        if rob and rob.get("disturbance_resisted") is not None:
            out.append(f"robust: pushes held {float(rob.get('disturbance_resisted') or 0):.2f} (the first ranking key)")
        if rob and rob.get("perturbations") == 0:
            out.append("robust: no pose perturbations (K = 0): ranked on the pushes, then nominal ε")
        elif rob:
            out.append(f"robust: P(force closure) = {float(rob.get('force_closure_probability') or 0):.2f}, "
                       f"ε q25 = {float(rob.get('epsilon_q25') or 0):.4g} over {rob.get('perturbations')} "
                       f"perturbations")
    if sim:
        out.append(f"simulation: {'held' if sim.get('held') else 'NOT held'}, moved at most "
                   f"{float(sim.get('max_displacement_m') or 0) * 1e3:.2f} mm, "
                   f"{float(sim.get('max_rotation_deg') or 0):.2f}°")
    return out


def plan_scene(plan: ShowPlan, hand: Hand | None, notes: tuple[str, ...] = ()) -> Scene:
    """The scene of one plan: object, regions, contacts, pyramids, forces, palm axes, hand at its postures."""
    o = plan.plan.object
    length = 0.8 * float(np.max(o.a))
    surface = superquadric_surface(o.a, o.epsilon, o.position, o.rotation)
    items: list[Item] = [surface]
    contacts, legend = contact_items(plan, length)
    items += contacts + crossing_items(plan, 0.07 * length)
    postures: dict[str, np.ndarray] = {}
    geometry = None
    if hand is not None:
        postures = {"open": clamp_open(hand), **plan.postures}
        geometry = hand_geometry(hand, postures)
        items += sweep_items(hand, plan.plan.settings.samples_per_finger, plan.plan.settings.seed)
    items += palm_axes(length)
    first = "pregrasp" if "pregrasp" in postures else "open"
    centre, radius = focus(surface.vertices, plan, geometry.vertices[first] if geometry else None)
    return Scene(title=f"{plan.plan.hand.name} · {o.name} · {plan.plan.status}", items=tuple(items), hand=geometry,
                 postures=tuple(postures), posture=first, text=(*notes, *plan_text(plan)),
                 legend=(legend,) if legend else (), scale=radius, centre=centre)


def sim_scene(sim: ShowSim, hand: Hand | None, notes: tuple[str, ...] = ()) -> Scene:
    """A plan's scene plus the simulation: the fingers at release, the object's path, the verdict."""
    base = plan_scene(sim.plan, None, ())
    items = list(base.items)
    if sim.path is not None and len(sim.path) > 1:
        items.append(Polyline("path", "object path", sim.path, COLOURS["path"], 0.0015))
    geometry, postures = None, tuple[str, ...]()
    if hand is not None:
        pose = {"open": clamp_open(hand), **sim.plan.postures}
        if sim.at_release is not None:
            pose["released"] = sim.at_release
        geometry = hand_geometry(hand, pose)
        items += sweep_items(hand, sim.plan.plan.settings.samples_per_finger, sim.plan.plan.settings.seed)
        postures = tuple(pose)
    verdict = "HELD" if sim.held else "DROPPED"
    text = (f"simulation: {verdict} (under gravity: {'held' if sim.held_under_gravity else 'not held'})",
            *_sim_lines(sim), *notes, *plan_text(sim.plan))
    first = "released" if "released" in postures else ("pregrasp" if "pregrasp" in postures else "open")
    surface = next(it for it in items if isinstance(it, Mesh) and it.layer == "object")
    centre, radius = focus(surface.vertices, sim.plan, geometry.vertices[first] if geometry else None)
    return Scene(title=f"{sim.plan.plan.hand.name} · {sim.plan.plan.object.name} · simulation: {verdict.lower()}",
                 items=tuple(items), hand=geometry, postures=postures, posture=first, text=text,
                 legend=base.legend, scale=radius, centre=centre)


def _sim_lines(sim: ShowSim) -> list[str]:
    """Per phase after release: the object's largest displacement and rotation."""
    out = []
    for ph in sim.raw.get("phases") or []:
        if isinstance(ph, dict) and "max_displacement_m" in ph:
            out.append(f"  {ph.get('name')}: moved {float(ph['max_displacement_m']) * 1e3:.2f} mm, "
                       f"turned {float(ph.get('max_rotation_deg', 0)):.2f}°, held {ph.get('held')}")
    return out


def hand_scene(hand: Hand, source: str) -> Scene:
    """A hand alone: its collision geometry and skeleton from open to closed, sweeps, palm axes."""
    lo, hi = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    q0 = clamp_open(hand)
    far = np.where(np.abs(hi - q0) >= np.abs(q0 - lo), hi, lo)
    pose = {f"{int(s * 100)}% closed": q0 + s * (far - q0) for s in HAND_STROKES}
    geometry = hand_geometry(hand, pose)
    centre, radius = bounds([*geometry.vertices.values(), *(s.reshape(-1, 3) for s in geometry.skeleton.values())])
    items: list[Item] = [*sweep_items(hand, 60, 0), *palm_axes(0.3 * radius)]
    fingers = ", ".join(f"{f.name} (tip {f.tip})" for f in hand.fingers)
    text = (f"hand {hand.name} from {source}", f"actuators: {', '.join(hand.actuators)}",
            "limits: " + ", ".join(f"[{a:.3g}, {b:.3g}]" for a, b in zip(lo, hi, strict=True)),
            f"fingers: {fingers}", *(f"warning: {w}" for w in hand.warnings[:6]))
    return Scene(title=f"hand {hand.name}", items=tuple(items), hand=geometry, postures=tuple(pose),
                 posture=next(iter(pose)), text=text, scale=radius, centre=centre)
