"""Build a MuJoCo MJCF model (an XML string) from a `Hand`, optionally with a superquadric object.

The hand's kinematic tree becomes nested bodies (joint origin → body pose, joint axis in the body
frame, as in URDF); collision shapes become geoms (meshes as their convex hull, inline vertex data,
so the model is one self-contained file: MuJoCo collides meshes by their convex hull anyway);
couplings become joint equality constraints (quartic polynomials, fitted on the actuator range);
passive joints are held at rest by equality constraints; each motor gets a position actuator whose
gain is the profile's stiffness. Pure numpy: MuJoCo is only needed to compile the string.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any
from xml.sax.saxutils import quoteattr

import numpy as np

from eegrasp.constants import GRAVITY
from eegrasp.sim.sqmesh import superquadric_mesh

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand, Joint, Shape

#: default motor stiffness when the profile gives none (N·m/rad, or N/m for prismatic motors)
DEFAULT_STIFFNESS = 1.0
#: default tip friction when the finger states none
DEFAULT_FRICTION = 0.5
#: collision bit masks: hand geoms touch the object only (no self-collision, no palm-finger jams)
HAND_CONTYPE, HAND_CONAFFINITY = 1, 2
OBJECT_CONTYPE, OBJECT_CONAFFINITY = 2, 1


@dataclass(frozen=True)
class SimSettings:
    """Numerical and physical settings of the generated model (documented in docs/simulate.md)."""

    timestep: float = 0.002  # s
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0  # frictional/normal impedance ratio: less creep in grasps
    contact_solref: tuple[float, float] = (0.004, 1.0)  # time constant (s), damping ratio
    contact_solimp: tuple[float, float, float] = (0.95, 0.99, 0.0005)
    coupling_solref: tuple[float, float] = (0.004, 1.0)
    gravity: tuple[float, float, float] = (0.0, 0.0, -GRAVITY)
    motor_bandwidth: float = 50.0  # rad/s: natural frequency of each motor with its position loop
    motor_damping_ratio: float = 1.0
    joint_armature: float = 1e-6  # coupled/passive joints: numerical regularisation only
    link_density: float = 1000.0  # kg/m³ for link inertia from collision geometry
    mesh_rings: int = 24  # superquadric mesh resolution (rings, meridians = 2 × rings)
    maxhullvert: int = 64  # vertices kept per hand convex hull
    pad_torsion: float = 0.002  # m: torsional friction of a finger pad when the plan states none


@dataclass(frozen=True)
class SceneObject:
    """The simulated object: a superquadric at its planned pose, with mass and friction."""

    name: str
    a: tuple[float, float, float]
    epsilon: tuple[float, float]
    position: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]  # object frame → palm frame
    mass: float
    friction: float = DEFAULT_FRICTION
    hold: bool = True  # weld it in place at the start (released by the scenario)


@dataclass(frozen=True)
class CouplingFit:
    """One coupled joint as MuJoCo sees it: y = c0 + c1 x + … + c4 x^4 over the source range."""

    joint: str
    source: str | None  # actuated joint, or None for a joint held at rest
    coef: tuple[float, float, float, float, float]
    max_error: float  # rad (or m) over the source's range; 0 for exact (linear) couplings
    exact: bool
    kind: str  # "linear", "polynomial" or "rest"


@dataclass(frozen=True)
class MjcfModel:
    """A generated model: the XML and what was decided while building it."""

    xml: str
    hand: str
    actuators: tuple[str, ...]
    stiffness: tuple[float, ...]
    couplings: tuple[CouplingFit, ...]
    link_finger: dict[str, str | None]  # link → finger that owns it (None: palm / shared)
    body_of_link: dict[str, str]
    object_body: str | None
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def coupling_summary(self) -> list[dict[str, Any]]:
        """JSON-ready list of the couplings with their fit errors."""
        return [
            {
                "joint": c.joint,
                "source": c.source,
                "kind": c.kind,
                "polycoef": list(c.coef),
                "max_fit_error": c.max_error,
            }
            for c in self.couplings
        ]


# ------------------------------------------------------------------------------------ helpers
def _f(v: float) -> str:
    """Format one float compactly and deterministically (no '-0')."""
    v = float(v)
    if v == 0.0 or abs(v) < 1e-15:
        return "0"
    return f"{v:.10g}"


def _vec(values: Any) -> str:
    """Space-separated floats for an XML attribute."""
    return " ".join(_f(v) for v in np.asarray(values, dtype=float).ravel())


def mat_to_quat(R: np.ndarray) -> np.ndarray:
    """Rotation matrix → unit quaternion (w, x, y, z) with w ≥ 0 (MuJoCo's order)."""
    R = np.asarray(R, dtype=float)
    t = np.trace(R)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = np.array([0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s])
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = np.array([(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s])
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = np.array([(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s])
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = np.array([(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s])
    q /= np.linalg.norm(q)
    return -q if q[0] < 0 else q


def _join(*parts: str) -> str:
    """Join non-empty attribute strings with single spaces."""
    return " ".join(p for p in parts if p)


def _pose_attrs(T: np.ndarray) -> str:
    """pos/quat attributes of a 4×4 transform (omitted when identity)."""
    T = np.asarray(T, dtype=float)
    out = []
    if np.any(np.abs(T[:3, 3]) > 1e-15):
        out.append(f'pos="{_vec(T[:3, 3])}"')
    q = mat_to_quat(T[:3, :3])
    if abs(q[0] - 1.0) > 1e-15:
        out.append(f'quat="{_vec(q)}"')
    return " ".join(out)


def _hull_vertices(vertices: np.ndarray) -> np.ndarray | None:
    """Vertices of the convex hull of a point set (sorted, deterministic), None if degenerate."""
    from scipy.spatial import ConvexHull, QhullError

    v = np.asarray(vertices, dtype=float)
    if len(v) < 4:
        return None
    try:
        hull = ConvexHull(v)
    except (QhullError, ValueError):
        return None
    return v[np.sort(hull.vertices)]


def link_fingers(hand: Hand) -> dict[str, str | None]:
    """Map each link to the finger whose chain alone contains it (None for palm/shared links)."""
    owners: dict[str, list[str]] = {link: [] for link in hand.links}
    for finger in hand.fingers:
        for link in finger.links:
            owners.setdefault(link, []).append(finger.name)
    out: dict[str, str | None] = {}
    for link, names in owners.items():
        out[link] = names[0] if len(set(names)) == 1 else None
    # links below a finger's tip (e.g. a tip frame) belong to that finger too
    children: dict[str, list[str]] = {}
    for j in hand.joints:
        children.setdefault(j.parent, []).append(j.child)
    for finger in hand.fingers:
        stack = list(children.get(finger.links[-1], [])) if finger.links else []
        while stack:
            link = stack.pop()
            if out.get(link) is None and not owners.get(link):
                out[link] = finger.name
            stack.extend(children.get(link, []))
    return out


# --------------------------------------------------------------------------------- couplings
def _polyfit(x: np.ndarray, y: np.ndarray, deg: int) -> tuple[tuple[float, float, float, float, float], float]:
    """Least-squares polynomial y(x) of degree `deg` as 5 monomial coefficients, and its max error."""
    poly = np.polynomial.Polynomial.fit(x, y, deg).convert()
    c = np.zeros(5)
    c[: len(poly.coef)] = poly.coef
    err = float(np.max(np.abs(np.polynomial.polynomial.polyval(x, c) - y)))
    return (float(c[0]), float(c[1]), float(c[2]), float(c[3]), float(c[4])), err


def fit_couplings(hand: Hand, samples: int = 201) -> tuple[CouplingFit, ...]:
    """Express every non-actuated, non-fixed joint as a quartic of its actuated root (or at rest).

    The target is `hand.joint_positions` (the hand's own coupling evaluation, chains resolved,
    clamping included) sampled over the root actuator's range; linear couplings come out exact,
    nonlinear ones are least-squares quartics whose max error is reported.
    """
    na = len(hand.actuators)
    lo = np.asarray(hand.actuator_lower, dtype=float)
    hi = np.asarray(hand.actuator_upper, dtype=float)
    base = np.clip(np.zeros(na), lo, hi)
    fits: list[CouplingFit] = []
    for jidx, joint in enumerate(hand.joints):
        if joint.type == "fixed" or joint.name in hand.actuator_index:
            continue
        root = hand.mimic_root(joint.name) if joint.mimic is not None and not joint.passive else None
        if root is None:
            rest = float(joint.rest or 0.0)
            fits.append(CouplingFit(joint.name, None, (rest, 0.0, 0.0, 0.0, 0.0), 0.0, True, "rest"))
            continue
        a = hand.actuator_index[root]
        x = np.linspace(lo[a], hi[a], samples)
        qa = np.tile(base, (samples, 1))
        qa[:, a] = x
        y = np.asarray(hand.joint_positions(qa), dtype=float)[:, jidx]
        c1, err1 = _polyfit(x, y, 1)
        if err1 <= 1e-9 * max(1.0, float(np.max(np.abs(y)))):
            fits.append(CouplingFit(joint.name, root, c1, 0.0, True, "linear"))
        else:
            c4, err4 = _polyfit(x, y, 4)
            fits.append(CouplingFit(joint.name, root, c4, err4, False, "polynomial"))
    return tuple(fits)


# ----------------------------------------------------------------------------------- builder
#: the tiny inertia of a body without collision geometry (MuJoCo needs a mass on every moving body)
_MASSLESS = '<inertial pos="0 0 0" mass="0.001" diaginertia="1e-08 1e-08 1e-08"/>'


@dataclass(frozen=True)
class _Motors:
    """The position servos: stiffness (na,), optional torque limits (na,), and what was assumed."""

    stiffness: np.ndarray
    torque_limit: np.ndarray | None
    warnings: tuple[str, ...] = ()

    def armature(self, i: int, s: SimSettings) -> tuple[float, float]:
        """Rotor armature and damping that give motor `i` the settings' bandwidth and damping ratio."""
        A = self.stiffness[i] / s.motor_bandwidth**2
        return A, 2.0 * s.motor_damping_ratio * math.sqrt(self.stiffness[i] * A)


@dataclass(frozen=True)
class _Geom:
    """One collision shape as MJCF: its type/size attributes (None: skipped), a mesh asset, a warning."""

    attrs: str | None
    asset: str | None = None
    warning: str | None = None


@dataclass(frozen=True)
class _Fragment:
    """Part of the document: <worldbody> lines, <asset> and <equality> lines, warnings, geoms made."""

    lines: tuple[str, ...] = ()
    assets: tuple[str, ...] = ()
    equality: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()
    geoms: int = 0


def _merge(*parts: _Fragment) -> _Fragment:
    """The fragments one after the other."""
    return _Fragment(
        lines=tuple(x for p in parts for x in p.lines),
        assets=tuple(x for p in parts for x in p.assets),
        equality=tuple(x for p in parts for x in p.equality),
        warnings=tuple(x for p in parts for x in p.warnings),
        geoms=sum(p.geoms for p in parts),
    )


@dataclass(frozen=True)
class _Tree:
    """What every body of the hand needs: the hand, its joints by parent link, owners, friction, motors."""

    hand: Hand
    children: dict[str, list[Joint]]
    body_of_link: dict[str, str]
    owner: dict[str, str | None]
    friction: dict[str | None, tuple[float, float]]
    motors: _Motors
    settings: SimSettings


def _motors(hand: Hand, stiffness: np.ndarray | list[float] | None) -> _Motors:
    """Motor stiffness as given, else the hand's data, else DEFAULT_STIFFNESS (with a warning)."""
    na = len(hand.actuators)
    warnings: list[str] = []
    if stiffness is None:
        data_k = hand.data.stiffness
        if data_k is None:
            warnings.append(
                f"hand {hand.name!r} states no motor stiffness; using {DEFAULT_STIFFNESS} per motor "
                "(add hand data stiffness to the profile)"
            )
            stiffness = np.full(na, DEFAULT_STIFFNESS)
        else:
            stiffness = data_k
    K = np.asarray(stiffness, dtype=float).reshape(-1)
    if K.shape != (na,) or np.any(K <= 0) or not np.all(np.isfinite(K)):
        raise ValueError(f"stiffness must be {na} positive numbers, got {K.tolist()}")
    torque_limit = hand.data.torque_limit
    return _Motors(K, torque_limit, tuple(warnings))


def _friction_table(
    hand: Hand, finger_friction: dict[str, tuple[float, float]] | None
) -> dict[str | None, tuple[float, float]]:
    """(sliding, torsional) friction per finger, overrides applied; key None: the palm (least sliding)."""
    finger_names = {f.name for f in hand.fingers}
    friction: dict[str | None, tuple[float, float]] = {}
    for f in hand.fingers:
        mu, gamma = f.friction, f.torsion_friction
        friction[f.name] = (float(mu) if mu is not None else DEFAULT_FRICTION, float(gamma or 0.0))
    for name, val in (finger_friction or {}).items():
        if name in finger_names:
            friction[name] = (float(val[0]), float(val[1]))
    palm_mu = min((v[0] for v in friction.values()), default=DEFAULT_FRICTION)
    friction[None] = (palm_mu, 0.0)
    return friction


def _shape_geom(link: str, k: int, shape: Shape, s: SimSettings) -> _Geom:
    """The geom type and size of one collision shape; a mesh becomes its convex hull, an asset."""
    name = quoteattr(f"{link}/{k}")
    size = np.asarray(shape.size or (), dtype=float)
    if shape.kind == "box":
        return _Geom(f'type="box" size="{_vec(size / 2)}"')
    if shape.kind == "cylinder":
        return _Geom(f'type="cylinder" size="{_f(size[0])} {_f(size[1] / 2)}"')
    if shape.kind == "sphere":
        return _Geom(f'type="sphere" size="{_f(size[0])}"')
    if shape.kind == "mesh":
        assert shape.vertices is not None, "collision meshes are loaded for simulation"
        hv = _hull_vertices(shape.vertices)
        if hv is None:
            return _Geom(None, warning=f"link {link!r}: collision mesh {k} is degenerate (flat); skipped")
        asset = f'    <mesh name={name} inertia="convex" maxhullvert="{s.maxhullvert}" vertex="{_vec(hv)}"/>'
        return _Geom(f'type="mesh" mesh={name}', asset=asset)
    return _Geom(None, warning=f"link {link!r}: unknown collision shape {shape.kind!r}; skipped")


def _link_geoms(tree: _Tree, link: str, indent: str) -> _Fragment:
    """The <geom> lines of one link's collision shapes, with its finger's friction and the hand's bits."""
    mu, gamma = tree.friction[tree.owner.get(link)]
    gamma = gamma if gamma > 0 else tree.settings.pad_torsion
    common = (
        f'contype="{HAND_CONTYPE}" conaffinity="{HAND_CONAFFINITY}" priority="1" '
        f'condim="{4 if gamma > 0 else 3}" friction="{_f(mu)} {_f(gamma)} 0.0001"'
    )
    lines: list[str] = []
    assets: list[str] = []
    warnings: list[str] = []
    for k, shape in enumerate(tree.hand.collision.get(link, ())):
        g = _shape_geom(link, k, shape, tree.settings)
        assets.extend([g.asset] if g.asset is not None else [])
        warnings.extend([g.warning] if g.warning is not None else [])
        if g.attrs is not None:
            name = quoteattr(f"{link}/{k}")
            lines.append(f"{indent}<geom {_join(f'name={name}', g.attrs, _pose_attrs(shape.origin), common)}/>")
    return _Fragment(tuple(lines), tuple(assets), warnings=tuple(warnings), geoms=len(lines))


def _joint_line(tree: _Tree, joint: Joint) -> str | None:
    """The <joint> of a moving joint (an actuated one with its range and rotor armature); None if fixed."""
    if joint.type == "fixed":
        return None
    s = tree.settings
    jtype = "slide" if joint.type == "prismatic" else "hinge"
    attrs = f'name={quoteattr(joint.name)} type="{jtype}" axis="{_vec(joint.axis)}"'
    if joint.name in tree.hand.actuator_index:
        A, _ = tree.motors.armature(tree.hand.actuator_index[joint.name], s)
        if joint.type != "continuous":
            attrs += f' range="{_f(joint.lower)} {_f(joint.upper)}"'
        attrs += f' armature="{_f(A)}"'
    else:
        attrs += f' armature="{_f(s.joint_armature)}" limited="false"'
    return f"<joint {attrs}/>"


def _body(tree: _Tree, link: str, attrs: str, joint: str | None, indent: str) -> _Fragment:
    """One <body>: its joint, its geoms (or a tiny inertia), then the bodies of its child links."""
    inner = indent + "  "
    geoms = _link_geoms(tree, link, inner)
    head = [f"{indent}<body {attrs}>"]
    if joint is not None:
        head.append(f"{inner}{joint}")
    if not geoms.lines:
        head.append(f"{inner}{_MASSLESS}")
    kids = [_child_body(tree, j, inner) for j in tree.children.get(link, [])]
    return _merge(_Fragment(tuple(head)), geoms, *kids, _Fragment((f"{indent}</body>",)))


def _child_body(tree: _Tree, joint: Joint, indent: str) -> _Fragment:
    """The body a joint carries: posed at the joint origin, gravity-compensated like the real servos."""
    name = quoteattr(tree.body_of_link[joint.child])
    attrs = _join(f"name={name}", _pose_attrs(joint.origin), 'gravcomp="1"')
    return _body(tree, joint.child, attrs, _joint_line(tree, joint), indent)


def _coupling_lines(couplings: tuple[CouplingFit, ...], s: SimSettings) -> tuple[str, ...]:
    """One polynomial joint equality per coupled (or rest-held) joint."""
    out = []
    for c in couplings:
        attrs = f"joint1={quoteattr(c.joint)}"
        if c.source is not None:
            attrs += f" joint2={quoteattr(c.source)}"
        out.append(
            f'    <joint name={quoteattr("couple/" + c.joint)} {attrs} polycoef="{_vec(c.coef)}" '
            f'solref="{_vec(s.coupling_solref)}"/>'
        )
    return tuple(out)


def _actuator_lines(hand: Hand, motors: _Motors, s: SimSettings) -> tuple[str, ...]:
    """One position servo per motor: stiffness, damping, control range and torque limit."""
    out = []
    for i, name in enumerate(hand.actuators):
        _, kv = motors.armature(i, s)
        attrs = (
            f'name={quoteattr(name)} joint={quoteattr(name)} kp="{_f(motors.stiffness[i])}" kv="{_f(kv)}" '
            f'ctrlrange="{_f(hand.actuator_lower[i])} {_f(hand.actuator_upper[i])}"'
        )
        tl = motors.torque_limit
        if tl is not None and np.isfinite(tl[i]) and tl[i] > 0:
            attrs += f' forcerange="{_f(-tl[i])} {_f(tl[i])}"'
        out.append(f"    <position {attrs}/>")
    return tuple(out)


def _object_fragment(obj: SceneObject, s: SimSettings) -> _Fragment:
    """The free object body with its superquadric mesh, and its weld when it starts held."""
    warnings = []
    if max(obj.epsilon) > 2.0:
        warnings.append(
            f"object {obj.name!r}: epsilon {list(obj.epsilon)} > 2 is not convex; MuJoCo collides its convex hull"
        )
    V, F = superquadric_mesh(obj.a, obj.epsilon, s.mesh_rings, 2 * s.mesh_rings)
    faces = " ".join(str(int(i)) for i in F.ravel())
    T = np.eye(4)
    T[:3, :3] = np.asarray(obj.rotation, dtype=float)
    T[:3, 3] = obj.position
    oattrs = _join('name="object"', _pose_attrs(T))
    lines = (
        f"    <body {oattrs}>",
        '      <freejoint name="object"/>',
        f'      <geom name="object" type="mesh" mesh="object" mass="{_f(obj.mass)}" '
        f'contype="{OBJECT_CONTYPE}" conaffinity="{OBJECT_CONAFFINITY}" condim="3" '
        f'friction="{_f(obj.friction)} 0 0.0001" rgba="0.85 0.45 0.2 1"/>',
        "    </body>",
    )
    weld = (f'    <weld name="hold" body1="object" solref="{_vec(s.coupling_solref)}"/>',) if obj.hold else ()
    asset = f'    <mesh name="object" inertia="convex" vertex="{_vec(V)}" face="{faces}"/>'
    return _Fragment(lines, (asset,), weld, tuple(warnings))


def _document(name: str, s: SimSettings, world: _Fragment, actuators: tuple[str, ...]) -> str:
    """The whole <mujoco> document: compiler, options, defaults, assets, world, equalities, servos."""
    xml = [
        f"<mujoco model={quoteattr('eegrasp_' + name)}>",
        "  <!-- generated by eegrasp (eegrasp model / eegrasp simulate); palm frame = world frame -->",
        '  <compiler angle="radian" autolimits="true" inertiafromgeom="auto"/>',
        f'  <option timestep="{_f(s.timestep)}" integrator="{s.integrator}" cone="{s.cone}" '
        f'impratio="{_f(s.impratio)}" gravity="{_vec(s.gravity)}"/>',
        "  <default>",
        f'    <geom density="{_f(s.link_density)}" solref="{_vec(s.contact_solref)}" '
        f'solimp="{_vec(s.contact_solimp)}" rgba="0.7 0.7 0.75 1"/>',
        "  </default>",
    ]
    if world.assets:
        xml += ["  <asset>", *world.assets, "  </asset>"]
    xml += [
        "  <worldbody>",
        '    <light name="top" pos="0 0 1" dir="0 0 -1" directional="true"/>',
        *world.lines,
        "  </worldbody>",
    ]
    if world.equality:
        xml += ["  <equality>", *world.equality, "  </equality>"]
    if actuators:
        xml += ["  <actuator>", *actuators, "  </actuator>"]
    xml.append("</mujoco>")
    return "\n".join(xml) + "\n"


def build_mjcf(
    hand: Hand,
    *,
    stiffness: np.ndarray | list[float] | None = None,
    obj: SceneObject | None = None,
    finger_friction: dict[str, tuple[float, float]] | None = None,
    settings: SimSettings | None = None,
) -> MjcfModel:
    """Generate the MJCF string for `hand` (and `obj`, if given) with the given motor stiffness."""
    s = settings or SimSettings()
    motors = _motors(hand, stiffness)
    couplings = fit_couplings(hand)
    owner = link_fingers(hand)
    root_body = "palm" if hand.root == "world" else hand.root
    body_of_link = {link: (root_body if link == hand.root else link) for link in hand.links}
    children: dict[str, list[Joint]] = {}
    for j in hand.joints:
        children.setdefault(j.parent, []).append(j)
    tree = _Tree(hand, children, body_of_link, owner, _friction_table(hand, finger_friction), motors, s)
    bodies = _body(tree, hand.root, f"name={quoteattr(root_body)}", None, "    ")
    bare = (f"hand {hand.name!r} has no collision geometry: nothing can touch the object",) if not bodies.geoms else ()
    parts = [bodies, _Fragment(equality=_coupling_lines(couplings, s), warnings=bare)]
    if obj is not None:
        parts.append(_object_fragment(obj, s))
    world = _merge(*parts)
    return MjcfModel(
        xml=_document(hand.name, s, world, _actuator_lines(hand, motors, s)),
        hand=hand.name,
        actuators=tuple(hand.actuators),
        stiffness=tuple(float(k) for k in motors.stiffness),
        couplings=couplings,
        link_finger=owner,
        body_of_link=body_of_link,
        object_body="object" if obj is not None else None,
        warnings=motors.warnings + world.warnings,
    )


def _mujoco_warning(message: str) -> None:
    """MuJoCo's warnings as Python warnings (one eegrasp line each on the CLI) instead of stdout and a
    MUJOCO_LOG.TXT in the working folder."""
    import warnings

    warnings.warn(f"MuJoCo: {' '.join(str(message).split())}", RuntimeWarning, stacklevel=1)


def compile_model(xml: str) -> Any:
    """Compile an MJCF string with MuJoCo, turning its error into a ValueError with the message."""
    import mujoco

    mujoco.set_mju_user_warning(_mujoco_warning)
    try:
        return mujoco.MjModel.from_xml_string(xml)
    except ValueError as exc:
        raise ValueError(f"MuJoCo rejected the generated model: {exc}") from exc


def with_keyframe(xml: str, name: str, qpos: np.ndarray, ctrl: np.ndarray) -> str:
    """The model with a `<keyframe>` holding a state (e.g. the grasp at release) for MuJoCo's viewer."""
    key = f'  <keyframe>\n    <key name={quoteattr(name)} qpos="{_vec(qpos)}" ctrl="{_vec(ctrl)}"/>\n  </keyframe>\n'
    head, sep, tail = xml.rpartition("</mujoco>")
    if not sep:
        raise ValueError("not an MJCF document")
    return head + key + sep + tail
