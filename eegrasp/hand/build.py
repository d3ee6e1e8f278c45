"""Assemble and validate a `Hand` from format-neutral raw pieces.

Readers (URDF, xacro, YAML) turn their files into `RawModel` (links, joints, shapes, each with
the place it came from) and `FingerSpec`s; `assemble` checks the tree, the couplings, the limits
and the fingers, loads meshes, and returns the one validated `Hand`. Every failure is an
`InputError` naming the file, the place and the fix.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from eegrasp import validate
from eegrasp.constants import MAX_FRICTION
from eegrasp.errors import InputError
from eegrasp.hand.expr import Expression, ExpressionError
from eegrasp.hand.files import resolve_uri
from eegrasp.hand.geometry import capsule_shape, ellipsoid_shape, inline_mesh_shape, mesh_shape, primitive_shape
from eegrasp.hand.model import (
    Finger,
    Hand,
    HandData,
    Joint,
    Mimic,
    Shape,
    joint_type,
    make_transform,
    primitive_kind,
)


@dataclass
class RawShape:
    """A collision element as read: kind box|cylinder|sphere|capsule|ellipsoid|mesh, origin, size
    (capsule: radius, length along z; ellipsoid: semi-axes) or mesh URI."""

    kind: str
    place: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    size: tuple[float, ...] = ()
    uri: str | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    vertices: np.ndarray | None = None  # kind "trimesh": a mesh given inline (MJCF compiled meshes)
    faces: np.ndarray | None = None


@dataclass
class RawLink:
    """A link as read, with its collision elements."""

    name: str
    place: str
    shapes: list[RawShape] = field(default_factory=list)


@dataclass
class RawJoint:
    """A joint as read; `lower`/`upper` None when absent."""

    name: str
    type: str
    parent: str
    child: str
    place: str
    xyz: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)
    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None
    mimic_joint: str | None = None
    multiplier: float = 1.0
    offset: float = 0.0
    expression: str | None = None
    passive: bool = False
    rest: float | None = None


@dataclass
class RawModel:
    """A kinematic description in format-neutral form."""

    name: str
    file: Path
    links: list[RawLink]
    joints: list[RawJoint]
    base_dir: Path
    packages: dict[str, Path] = field(default_factory=dict)
    root: str | None = None
    sources: list[str] = field(default_factory=list)


@dataclass
class FingerSpec:
    """A finger as declared (profile) or derived (SRDF): names only, checked by `assemble`."""

    name: str
    tip: str
    place: str
    contact_link: str | None = None
    contact_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    links: tuple[str, ...] = ()
    friction: float | None = None
    torsion_friction: float | None = None
    force_limit: float | None = None


@dataclass
class ActuatorSpec:
    """Per-actuator planning data as declared in a profile."""

    name: str
    place: str
    stiffness: float | None = None
    torque_limit: float | None = None
    torque_peak: float | None = None
    max_current_ma: float | None = None


@dataclass
class HandSpec:
    """Everything beyond kinematics: fingers, actuator order and data, options."""

    fingers: list[FingerSpec]
    fingers_file: object
    actuators: list[ActuatorSpec] | None = None
    actuators_file: object = None
    # a profile's `defaults:` for actuators: each listed actuator's unset values, or every actuated joint's
    # data when no `actuators:` list is given
    actuator_defaults: ActuatorSpec | None = None
    opposing_finger: str | None = None
    opposing_place: str = "opposing_finger"
    options: dict[str, bool | str] = field(default_factory=dict)
    motor_constants: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)
    name: str | None = None
    source: str | None = None


def nearest(name: str, choices: list[str] | tuple[str, ...]) -> str:
    """' (did you mean X?)' for the closest known name, or ''."""
    m = difflib.get_close_matches(name, list(choices), n=1)
    return f"did you mean {m[0]!r}?" if m else "use one of: " + ", ".join(list(choices)[:8])


def _build_joints(raw: RawModel, warnings: list[str]) -> tuple[list[str], list[RawJoint]]:
    """Check names and the tree; return (links in topological order, joints in topological order)."""
    f = raw.file
    link_names: dict[str, RawLink] = {}
    for link in raw.links:
        if link.name in link_names:
            raise InputError.at(f, link.place, f"link {link.name!r} is declared twice", "rename one of them")
        link_names[link.name] = link
    joint_names: set[str] = set()
    children: dict[str, list[RawJoint]] = {}
    parent_of: dict[str, RawJoint] = {}
    for j in raw.joints:
        if j.name in joint_names:
            raise InputError.at(f, j.place, f"joint {j.name!r} is declared twice", "rename one of them")
        joint_names.add(j.name)
        for role, ln in (("parent", j.parent), ("child", j.child)):
            if ln not in link_names:
                raise InputError.at(
                    f, f"{j.place}.{role}", f"joint {j.name!r} names undeclared link {ln!r}",
                    f"declare the link or fix the name ({nearest(ln, list(link_names))})",
                )
        if j.child in parent_of:
            raise InputError.at(
                f, j.place, f"link {j.child!r} is the child of both {parent_of[j.child].name!r} and {j.name!r}"
                " (a kinematic cycle or a link with two parents)", "give every link exactly one parent joint",
            )
        if j.parent == j.child:
            raise InputError.at(f, j.place, f"joint {j.name!r} connects link {j.child!r} to itself (a kinematic "
                                "cycle)", "use two different links")
        parent_of[j.child] = j
        children.setdefault(j.parent, []).append(j)
    roots = [n for n in link_names if n not in parent_of]
    if raw.root is not None:
        if raw.root not in link_names:
            raise InputError.at(f, "root", f"root link {raw.root!r} is not declared",
                                nearest(raw.root, list(link_names)))
        if raw.root in parent_of:
            raise InputError.at(f, "root", f"root link {raw.root!r} has a parent joint {parent_of[raw.root].name!r}",
                                "name the top link of the tree as root")
        roots = [raw.root] + [r for r in roots if r != raw.root]
    if not roots:
        raise InputError.at(f, None, "every link has a parent: the joints form a kinematic cycle",
                            "remove the joint that closes the loop")
    if len(roots) > 1:
        raise InputError.at(f, link_names[roots[1]].place, f"links {roots[0]!r} and {roots[1]!r} both have no "
                            "parent: the model is not one tree", "connect every link to the root with a joint")
    order_links = [roots[0]]
    order_joints: list[RawJoint] = []
    k = 0
    while k < len(order_links):
        for j in children.get(order_links[k], []):
            order_joints.append(j)
            order_links.append(j.child)
        k += 1
    if len(order_links) != len(link_names):
        loose = [n for n in link_names if n not in set(order_links)]
        raise InputError.at(f, link_names[loose[0]].place, f"links {loose[:4]} are not reachable from the root "
                            f"{roots[0]!r}: their joints form a kinematic cycle", "break the loop")
    return order_links, order_joints


MAX_OFFSET_M = 10.0  # a joint more than 10 m from its parent is a unit error, and overflows FK downstream
MAX_LIMIT = 1e6


def _make_joint(j: RawJoint, file: object) -> Joint:
    place = j.place
    jt = joint_type(j.type)
    if jt is None:
        raise InputError.at(file, f"{place}.type", f"unknown joint type {j.type!r}",
                            "use revolute, continuous, prismatic or fixed")
    for v, what in ((j.lower, "lower limit"), (j.upper, "upper limit"), (j.velocity, "velocity limit"),
                    (j.effort, "effort limit"), (j.multiplier, "mimic multiplier"), (j.offset, "mimic offset"),
                    (j.rest, "rest position")):
        validate.optional_number(file, place, v, what)
    for v, what, tag in ((j.velocity, "velocity limit", "velocity"), (j.effort, "effort limit", "effort")):
        if v is not None and v < 0:  # a magnitude: a negative one was read as "none stated"
            raise InputError.at(file, place, f"{what} {v:g} is negative", f"give the {tag} limit as a magnitude "
                                "(≥ 0; 0 or no attribute: none stated)")
    for vec, what in ((j.xyz, "origin xyz"), (j.rpy, "origin rpy"), (j.axis, "axis")):
        if len(vec) != 3 or not all(math.isfinite(float(c)) for c in vec):
            raise InputError.at(file, place, f"{what} {list(vec)} must be three finite numbers", f"fix the {what}")
    if max(abs(float(c)) for c in j.xyz) > MAX_OFFSET_M:
        raise InputError.at(file, place, f"origin xyz {list(j.xyz)} is more than {MAX_OFFSET_M} m from the parent",
                            "give the origin in metres")
    for v, what in ((j.lower, "lower limit"), (j.upper, "upper limit")):
        if v is not None and abs(v) > MAX_LIMIT:
            raise InputError.at(file, place, f"{what} {v} is beyond ±{MAX_LIMIT:g}", "give the limit in rad or m")
    axis = np.asarray(j.axis, dtype=float)
    norm = float(np.linalg.norm(axis))
    if jt in ("revolute", "continuous", "prismatic"):
        if norm < 1e-12:
            raise InputError.at(file, f"{place}.axis", f"joint {j.name!r} has a zero axis", "give a unit axis")
        axis = axis / norm
    else:
        axis = np.array([1.0, 0.0, 0.0]) if norm < 1e-12 else axis / norm
    if jt in ("revolute", "prismatic"):
        if j.lower is None or j.upper is None:
            raise InputError.at(file, f"{place}.limits", f"{jt} joint {j.name!r} needs lower and upper limits",
                                "add <limit lower=… upper=…/> (or limits: {lower, upper})")
        lower, upper = float(j.lower), float(j.upper)
    elif jt == "continuous":
        lower = -math.inf if j.lower is None else float(j.lower)
        upper = math.inf if j.upper is None else float(j.upper)
        if lower == upper:  # URDF continuous joints often carry a dummy 0/0 limit
            lower, upper = -math.inf, math.inf
    else:
        lower = upper = 0.0
    if lower > upper:
        raise InputError.at(file, f"{place}.limits", f"joint {j.name!r} has lower limit {lower} > upper {upper}",
                            "swap or correct the limits")
    lo_c = max(lower, -math.pi) if jt == "continuous" else lower
    hi_c = min(upper, math.pi) if jt == "continuous" else upper
    if j.rest is not None:
        if not lo_c <= j.rest <= hi_c:
            raise InputError.at(file, f"{place}.rest", f"rest {j.rest} is outside [{lo_c}, {hi_c}]",
                                "give a rest position inside the limits")
        rest = float(j.rest)
    else:
        rest = min(max(0.0, lo_c), hi_c)
    mimic = None
    if j.mimic_joint is not None:
        expr = None
        if j.expression is not None:
            try:
                expr = Expression.compile(j.expression)
            except ExpressionError as exc:
                raise InputError.at(file, f"{place}.mimic", f"joint {j.name!r}: nlFunPos {j.expression!r} is "
                                    f"refused: {exc}", "use only x, numbers, + - * / ^, () and muParser "
                                    "functions") from None
        mimic = Mimic(joint=j.mimic_joint, multiplier=float(j.multiplier), offset=float(j.offset), expression=expr)
    return Joint(name=j.name, type=jt, parent=j.parent, child=j.child, origin=make_transform(j.xyz, j.rpy),
                 axis=axis, lower=lower, upper=upper, velocity=j.velocity, effort=j.effort, mimic=mimic,
                 passive=bool(j.passive), rest=rest)


def _check_mimics(joints: list[Joint], raw_by_name: dict[str, RawJoint], file: object) -> None:
    by_name = {j.name: j for j in joints}
    for j in joints:
        if j.mimic is None:
            continue
        place = raw_by_name[j.name].place
        if j.mimic.joint not in by_name:
            raise InputError.at(file, f"{place}.mimic", f"joint {j.name!r} mimics unknown joint {j.mimic.joint!r}",
                                nearest(j.mimic.joint, list(by_name)))
        if by_name[j.mimic.joint].type == "fixed":
            raise InputError.at(file, f"{place}.mimic", f"joint {j.name!r} mimics fixed joint {j.mimic.joint!r}",
                                "mimic a moving joint")
        if j.type == "fixed":
            raise InputError.at(file, f"{place}.mimic", f"fixed joint {j.name!r} cannot mimic", "remove the mimic")
    for j in joints:
        seen = [j.name]
        cur = j
        while cur.mimic is not None:
            nxt = by_name[cur.mimic.joint]
            if nxt.name in seen:
                cycle = " -> ".join([*seen[seen.index(nxt.name):], nxt.name])
                raise InputError.at(file, f"{raw_by_name[j.name].place}.mimic", f"mimic cycle {cycle}",
                                    "make one joint of the cycle actuated (remove its mimic)")
            seen.append(nxt.name)
            cur = nxt
    # probe nonlinear couplings over their source range: a NaN there is a load-time error
    for j in joints:
        if j.mimic is None or j.mimic.expression is None:
            continue
        src = by_name[j.mimic.joint]
        lo, hi = (-math.pi, math.pi) if src.continuous else (src.lower, src.upper)
        xs = np.unique(np.concatenate([np.linspace(lo, hi, 65), np.clip(np.linspace(-1.0, 1.0, 9), lo, hi)]))
        with np.errstate(all="ignore"):
            v, _ = j.mimic.expression.value_and_derivative(xs)
        bad = ~np.isfinite(v)
        if np.any(bad):
            raise InputError.at(file, f"{raw_by_name[j.name].place}.mimic",
                                f"nlFunPos {j.mimic.expression.text!r} of joint {j.name!r} is undefined (NaN or "
                                f"infinite) at {src.name} = {float(xs[bad][0]):.4g}, inside its range "
                                f"[{lo:.4g}, {hi:.4g}]", "check the expression's domain over the whole joint range")


def _shapes(raw: RawModel, mesh_cache: dict, load_collision: bool) -> dict[str, tuple[Shape, ...]]:
    out: dict[str, tuple[Shape, ...]] = {}
    for link in raw.links:
        shapes: list[Shape] = []
        for s in link.shapes:
            origin = make_transform(s.xyz, s.rpy)
            if s.kind == "mesh":
                assert s.uri is not None
                path = resolve_uri(s.uri, raw.base_dir, raw.packages, raw.file, s.place)
                if load_collision:
                    shapes.append(mesh_shape(origin, path, s.scale, raw.file, s.place, mesh_cache))
                else:
                    shapes.append(Shape(kind="mesh", origin=origin, source=str(path), scale=s.scale))
            elif (kind := primitive_kind(s.kind)) is not None:
                shapes.append(primitive_shape(kind, origin, s.size, raw.file, s.place))
            elif s.kind == "trimesh":
                assert s.vertices is not None and s.faces is not None
                shapes.append(inline_mesh_shape(origin, s.vertices, s.faces, raw.file, s.place))
            elif s.kind == "capsule":
                shapes.append(capsule_shape(origin, s.size[0], s.size[1], raw.file, s.place))
            elif s.kind == "ellipsoid":
                shapes.append(ellipsoid_shape(origin, s.size, raw.file, s.place))
            else:
                raise InputError.at(raw.file, s.place, f"unknown collision geometry {s.kind!r}",
                                    "use box, cylinder, sphere or mesh")
        out[link.name] = tuple(shapes)
    return out


def validate_tree(raw: RawModel) -> None:
    """Check the tree (one root, no cycles), every joint and the mimic couplings, as `assemble` does.

    Every walk up the parent joints (SRDF chains, finger inference, depths) assumes a tree; on a joint
    cycle it would loop for ever, so readers call this before walking.
    """
    _, raw_joints = _build_joints(raw, [])
    _check_mimics([_make_joint(j, raw.file) for j in raw_joints], {j.name: j for j in raw_joints}, raw.file)


def _check_finger_names(spec: HandSpec, link_order: list[str], fingers_file: object) -> None:
    """At least one finger, no name twice, every tip and contact link a link of the hand."""
    if not spec.fingers:
        raise InputError.at(fingers_file, "fingers", "the hand has no fingers",
                            "declare fingers (profile `fingers:`) or SRDF groups with collision geometry")
    link_set = set(link_order)
    seen_f: set[str] = set()
    for fs in spec.fingers:
        if fs.name in seen_f:
            raise InputError.at(fingers_file, fs.place, f"finger {fs.name!r} is declared twice", "rename one")
        seen_f.add(fs.name)
        for what, ln in (("tip", fs.tip), ("contact link", fs.contact_link or fs.tip)):
            if ln not in link_set:
                raise InputError.at(fingers_file, fs.place, f"finger {fs.name!r}: {what} {ln!r} is not a link of "
                                    "the hand", nearest(ln, link_order))


@dataclass(frozen=True)
class _Mounts:
    """The joints with floating/planar mounts frozen, and the warnings saying so."""

    joints: list[Joint]
    warnings: tuple[str, ...]


def _freeze_mounts(joints: list[Joint], spec: HandSpec, raw_by_name: dict[str, RawJoint], file: object) -> _Mounts:
    """Floating/planar joints: a mount upstream of every tip is frozen, anything else is an error."""
    parent_joint = {j.child: j for j in joints}

    def path(link: str) -> list[str]:
        out = []
        while link in parent_joint:
            out.append(parent_joint[link].name)
            link = parent_joint[link].parent
        return out

    tip_paths = [set(path(fs.contact_link or fs.tip)) | set(path(fs.tip)) for fs in spec.fingers]
    out = list(joints)
    warnings: list[str] = []
    for i, j in enumerate(joints):
        if j.type in ("floating", "planar"):
            if all(j.name in p for p in tip_paths):
                warnings.append(f"{j.type} joint {j.name!r} is upstream of every fingertip: frozen as a fixed mount")
                out[i] = Joint(name=j.name, type="fixed", parent=j.parent, child=j.child, origin=j.origin,
                               axis=j.axis, lower=0.0, upper=0.0)
            else:
                raise InputError.at(file, raw_by_name[j.name].place, f"{j.type} joint {j.name!r} lies on the path "
                                    "to a fingertip", "model the finger with revolute/prismatic joints")
    return _Mounts(out, tuple(warnings))


def _actuator_order(raw_joints: list[RawJoint], by_name: dict[str, Joint], spec: HandSpec, file: object) -> list[str]:
    """The motor order: the profile's (which must list every actuated joint), else document order."""
    actuated = [j.name for j in raw_joints if by_name[j.name].actuated]
    if spec.actuators:
        names = [a.name for a in spec.actuators]
        for a in spec.actuators:
            if a.name not in by_name:
                raise InputError.at(spec.actuators_file, a.place, f"actuator {a.name!r} is not a joint of the hand",
                                    nearest(a.name, actuated))
            if not by_name[a.name].actuated:
                why = "a mimic" if by_name[a.name].mimic else ("passive" if by_name[a.name].passive else "fixed")
                raise InputError.at(spec.actuators_file, a.place, f"actuator {a.name!r} is {why}, not actuated",
                                    f"list only actuated joints: {actuated}")
        missing = [n for n in actuated if n not in names]
        if missing:
            raise InputError.at(spec.actuators_file, "actuators", f"actuated joints {missing} have no entry",
                                "list every actuated joint under actuators:")
        order = names
    else:
        order = actuated
    if not order:
        raise InputError.at(file, "joints", "the hand has no actuated joint", "make at least one joint actuated")
    return order


def _per_actuator(spec: HandSpec, attr: str) -> np.ndarray | None:
    """One profile value per actuator (all given and > 0), or None when no actuator gives it."""
    if not spec.actuators:
        return None
    vals = [getattr(a, attr) for a in spec.actuators]
    if all(v is None for v in vals):
        return None
    for a, v in zip(spec.actuators, vals, strict=True):
        if v is None:
            raise InputError.at(spec.actuators_file, f"{a.place}.{attr}", f"{attr} is set for some actuators "
                                f"but not for {a.name!r}", f"give {attr} for every actuator")
        if not math.isfinite(v) or v <= 0:
            raise InputError.at(spec.actuators_file, f"{a.place}.{attr}", f"{attr} {v} must be > 0",
                                f"give a positive {attr}")
    return np.array(vals, dtype=float)


_ACTUATOR_DATA = ("stiffness", "torque_limit", "torque_peak", "max_current_ma")


def _with_default_actuators(spec: HandSpec, order: list[str]) -> HandSpec:
    """`spec` with the profile's defaults in every actuator value it leaves unset — one entry per actuated
    joint (motor order) when it lists no actuators itself."""
    d = spec.actuator_defaults
    if d is None:
        return spec
    if not spec.actuators:
        return dataclasses.replace(spec, actuators=[dataclasses.replace(d, name=n) for n in order])
    acts = [dataclasses.replace(a, **{k: getattr(d, k) for k in _ACTUATOR_DATA if getattr(a, k) is None})
            for a in spec.actuators]
    return dataclasses.replace(spec, actuators=acts)


def _hand_data(spec: HandSpec) -> HandData:
    """The planning data of the motors: stiffness, torque limits, current limits, motor constants."""
    return HandData(stiffness=_per_actuator(spec, "stiffness"), torque_limit=_per_actuator(spec, "torque_limit"),
                    torque_peak=_per_actuator(spec, "torque_peak"),
                    max_current_ma=_per_actuator(spec, "max_current_ma"),
                    motor_constants=dict(spec.motor_constants))


@dataclass(frozen=True)
class _Fingers:
    """The checked fingers of a hand, and the warnings about them."""

    fingers: tuple[Finger, ...]
    warnings: tuple[str, ...]


def _fingers(hand: Hand, spec: HandSpec, fingers_file: object) -> _Fingers:
    """Each declared finger on the built hand: its chain, the actuators that move it, its pad data."""
    act_index = hand.actuator_index
    joints = hand.joints
    fingers = []
    warnings: list[str] = []
    for fs in spec.fingers:
        contact = fs.contact_link or fs.tip
        jids = hand.path_joints(contact)
        acts = sorted({act_index[r] for i in jids if (r := hand.mimic_root(joints[i].name)) is not None})
        links = fs.links or tuple(hand.links[hand.link_index[joints[i].child]] for i in jids)
        for v, what in ((fs.friction, "friction"), (fs.torsion_friction, "torsion_friction"),
                        (fs.force_limit, "force_limit")):
            if v is not None and (not math.isfinite(v) or v < 0):
                raise InputError.at(fingers_file, f"{fs.place}.{what}", f"{what} {v} must be ≥ 0", f"fix {what}")
        if fs.friction is not None and fs.friction > MAX_FRICTION:  # as an object file's friction
            raise InputError.at(fingers_file, f"{fs.place}.friction", f"friction μ = {fs.friction:g} is out of range",
                                f"give the pad–object friction coefficient, 0 < μ ≤ {MAX_FRICTION:g} (rubber on "
                                "steel: 0.5)")
        if not acts:
            warnings.append(f"finger {fs.name!r} is moved by no actuator")
        fingers.append(Finger(name=fs.name, tip=fs.tip, contact_link=contact,
                              contact_offset=np.asarray(fs.contact_offset, dtype=float), links=tuple(links),
                              actuator_ids=tuple(acts), friction=fs.friction,
                              torsion_friction=fs.torsion_friction, force_limit=fs.force_limit))
    if spec.opposing_finger is not None and spec.opposing_finger not in {x.name for x in fingers}:
        raise InputError.at(fingers_file, spec.opposing_place, f"opposing finger {spec.opposing_finger!r} is not a "
                            "finger", nearest(spec.opposing_finger, [x.name for x in fingers]))
    return _Fingers(tuple(fingers), tuple(warnings))


def assemble(raw: RawModel, spec: HandSpec, load_collision: bool = True) -> Hand:
    """Validate `raw` + `spec` and build the `Hand` (meshes loaded unless `load_collision` is False)."""
    warnings = list(spec.warnings)
    f = raw.file
    link_order, raw_joints = _build_joints(raw, warnings)
    raw_by_name = {j.name: j for j in raw_joints}
    joints = [_make_joint(j, f) for j in raw_joints]
    _check_mimics(joints, raw_by_name, f)
    collision = _shapes(raw, {}, load_collision)
    fingers_file = spec.fingers_file if spec.fingers_file is not None else f
    _check_finger_names(spec, link_order, fingers_file)
    mounts = _freeze_mounts(joints, spec, raw_by_name, f)
    joints = mounts.joints
    warnings.extend(mounts.warnings)
    order = _actuator_order(raw_joints, {j.name: j for j in joints}, spec, f)
    spec = _with_default_actuators(spec, order)
    tree = Hand(name=spec.name or raw.name, root=link_order[0], links=tuple(link_order), joints=tuple(joints),
                actuators=tuple(order), fingers=(), collision=collision, data=_hand_data(spec),
                opposing_finger=spec.opposing_finger, options=dict(spec.options), warnings=(),
                source=spec.source or str(raw.file), sources=tuple(raw.sources))
    fingers = _fingers(tree, spec, fingers_file)  # a finger's chain and actuators come from the built tree
    return dataclasses.replace(tree, fingers=fingers.fingers, warnings=(*warnings, *fingers.warnings))
