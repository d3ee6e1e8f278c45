"""The validated `Hand`: kinematic tree, couplings, fingers, collision shapes and hand data.

Every reader (YAML profile, URDF+SRDF, xacro) produces this one value; nothing downstream knows
the file format. Kinematics are batched numpy: configurations on the first axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from eegrasp.hand.expr import Expression

JointType = Literal["revolute", "continuous", "prismatic", "fixed"]
MountType = Literal["floating", "planar"]  # read from URDFs, frozen to "fixed" by the builder or refused
PrimitiveKind = Literal["box", "cylinder", "sphere"]
ShapeKind = Literal["box", "cylinder", "sphere", "mesh"]
JOINT_TYPES: tuple[JointType, ...] = get_args(JointType)
MOUNT_TYPES: tuple[MountType, ...] = get_args(MountType)
PRIMITIVE_KINDS: tuple[PrimitiveKind, ...] = get_args(PrimitiveKind)


def joint_type(name: str) -> JointType | MountType | None:
    """The joint type literal spelled `name`, or None when it is not one."""
    return next((t for t in (*JOINT_TYPES, *MOUNT_TYPES) if t == name), None)


def primitive_kind(name: str) -> PrimitiveKind | None:
    """The primitive solid literal spelled `name` (box, cylinder, sphere), or None."""
    return next((k for k in PRIMITIVE_KINDS if k == name), None)


@dataclass(frozen=True, eq=False)
class Mimic:
    """A coupling `q = multiplier·q_src + offset`, or a muParser `expression` in `x = q_src`."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0
    expression: Expression | None = None


@dataclass(frozen=True, eq=False)
class Joint:
    """One joint of the tree; `origin` is the parent→joint transform, `axis` a unit vector."""

    name: str
    type: JointType | MountType
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    velocity: float | None = None
    effort: float | None = None
    mimic: Mimic | None = None
    passive: bool = False
    rest: float = 0.0

    @property
    def actuated(self) -> bool:
        """Moved by its own actuator: not fixed, not a mimic, not passive."""
        return self.type != "fixed" and self.mimic is None and not self.passive

    @property
    def continuous(self) -> bool:
        """URDF continuous, or a revolute joint whose range spans a full turn."""
        return self.type == "continuous" or (
            self.type == "revolute" and self.upper - self.lower >= 2 * math.pi - 1e-12
        )


@dataclass(frozen=True, eq=False)
class Shape:
    """A collision solid in its link's frame: box (full extents), cylinder (radius, length
    along z), sphere (radius) or mesh (vertices already scaled, faces wound outward)."""

    kind: ShapeKind
    origin: np.ndarray
    size: tuple[float, ...] = ()
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None
    source: str | None = None
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass(frozen=True, eq=False)
class Finger:
    """A finger: its collision tip link, its planning contact point and its hand data."""

    name: str
    tip: str
    contact_link: str
    contact_offset: np.ndarray
    links: tuple[str, ...]
    actuator_ids: tuple[int, ...] = ()
    friction: float | None = None
    torsion_friction: float | None = None
    force_limit: float | None = None


@dataclass(frozen=True, eq=False)
class HandData:
    """Per-actuator planning data (arrays in actuator order, or None when not given)."""

    stiffness: np.ndarray | None = None
    torque_limit: np.ndarray | None = None
    torque_peak: np.ndarray | None = None
    max_current_ma: np.ndarray | None = None
    motor_constants: dict[str, float] = field(default_factory=dict)


def rpy_matrix(rpy: ArrayLike) -> np.ndarray:
    """URDF roll-pitch-yaw (fixed axes x, y, z) to a rotation matrix: Rz(yaw)·Ry(pitch)·Rx(roll)."""
    r, p, y = (float(v) for v in np.asarray(rpy, dtype=float).reshape(3))
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def make_transform(xyz: ArrayLike = (0.0, 0.0, 0.0), rpy: ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
    """A 4×4 homogeneous transform from a URDF-style origin."""
    T = np.eye(4)
    T[:3, :3] = rpy_matrix(rpy)
    T[:3, 3] = np.asarray(xyz, dtype=float).reshape(3)
    return T


@dataclass(frozen=True, eq=False)
class _Kinematics:
    """A hand's index tables and stacked joint data, derived once from its fields (`Hand._kin`)."""

    link_index: dict[str, int]
    joint_index: dict[str, int]
    actuator_index: dict[str, int]
    parent_joint: tuple[int, ...]  # per link: index of the joint whose child it is, −1 for the root
    parent_link: np.ndarray  # (nj,) int
    child_link: np.ndarray  # (nj,) int
    origins: np.ndarray  # (nj, 4, 4)
    axes: np.ndarray  # (nj, 3)
    rodrigues: np.ndarray  # (nj, 3, 9): I, K and K² of each joint's axis, flattened (`_all_rotations`)
    coupling_order: tuple[int, ...]  # joints in mimic-evaluation order (sources first)

    @classmethod
    def of(cls, hand: Hand) -> _Kinematics:
        """Build the tables; the builder already rejected unknown names and mimic cycles."""
        link_index = {n: i for i, n in enumerate(hand.links)}
        joint_index = {j.name: i for i, j in enumerate(hand.joints)}
        nj = len(hand.joints)
        parent_joint = [-1] * len(hand.links)
        for i, j in enumerate(hand.joints):
            parent_joint[link_index[j.child]] = i
        order: list[int] = []
        seen: set[int] = set()

        def visit(i: int) -> None:
            if i in seen:
                return
            m = hand.joints[i].mimic
            if m is not None and not hand.joints[i].passive:
                visit(joint_index[m.joint])
            seen.add(i)
            order.append(i)

        for i in range(nj):
            visit(i)
        return cls(
            link_index=link_index,
            joint_index=joint_index,
            actuator_index={n: i for i, n in enumerate(hand.actuators)},
            parent_joint=tuple(parent_joint),
            parent_link=np.array([link_index[j.parent] for j in hand.joints], dtype=int),
            child_link=np.array([link_index[j.child] for j in hand.joints], dtype=int),
            origins=np.stack([j.origin for j in hand.joints]) if nj else np.zeros((0, 4, 4)),
            axes=np.stack([j.axis for j in hand.joints]) if nj else np.zeros((0, 3)),
            rodrigues=np.stack([_rodrigues_terms(np.asarray(j.axis, float)) for j in hand.joints])
            if nj else np.zeros((0, 3, 9)),
            coupling_order=tuple(order),
        )


@dataclass(frozen=True, eq=False)
class Hand:
    """A validated end-effector. Build it with `eegrasp.hand.load_hand` or `build.assemble`."""

    name: str
    root: str
    links: tuple[str, ...]
    joints: tuple[Joint, ...]
    actuators: tuple[str, ...]
    fingers: tuple[Finger, ...]
    collision: dict[str, tuple[Shape, ...]]
    data: HandData
    opposing_finger: str | None = None
    options: dict[str, bool | str] = field(default_factory=dict)  # the profile's `options:` block
    warnings: tuple[str, ...] = ()
    source: str | None = None
    sources: tuple[str, ...] = ()
    notes: tuple[str, ...] = ()  # what was inferred from the tree, and why (printed by `check`)

    def __post_init__(self) -> None:
        self._kin  # noqa: B018 - build the index tables now: a malformed tree fails at construction

    @cached_property
    def _kin(self) -> _Kinematics:
        """Index tables and stacked joint data, built once per hand (cached on the instance)."""
        return _Kinematics.of(self)

    # ------------------------------------------------------------------ indices and lookups
    @property
    def link_index(self) -> dict[str, int]:
        """Link name → index into `links` and into FK outputs."""
        return self._kin.link_index

    @property
    def joint_index(self) -> dict[str, int]:
        """Joint name → index into `joints` and into joint-position vectors."""
        return self._kin.joint_index

    @property
    def actuator_index(self) -> dict[str, int]:
        """Actuator name → column in actuator vectors."""
        return self._kin.actuator_index

    @property
    def n_actuators(self) -> int:
        """Number of actuated joints (motors)."""
        return len(self.actuators)

    def joint(self, name: str) -> Joint:
        """The joint called `name`."""
        return self.joints[self.joint_index[name]]

    def finger(self, name: str) -> Finger:
        """The finger called `name` (KeyError if absent)."""
        for f in self.fingers:
            if f.name == name:
                return f
        raise KeyError(name)

    @property
    def actuator_lower(self) -> np.ndarray:
        """Lower actuator limits (continuous joints: −π)."""
        return np.array([self._limits(self.joint(a))[0] for a in self.actuators])

    @property
    def actuator_upper(self) -> np.ndarray:
        """Upper actuator limits (continuous joints: +π)."""
        return np.array([self._limits(self.joint(a))[1] for a in self.actuators])

    @staticmethod
    def _limits(j: Joint) -> tuple[float, float]:
        if j.type == "continuous" or not (math.isfinite(j.lower) and math.isfinite(j.upper)):
            return (-math.pi, math.pi)
        return (j.lower, j.upper)

    @property
    def actuator_rest(self) -> np.ndarray:
        """Rest position of each actuator (0 clamped into its limits unless overridden)."""
        return np.array([self.joint(a).rest for a in self.actuators])

    def parent_joint_of(self, link: str) -> Joint | None:
        """The joint whose child is `link` (None for the root)."""
        i = self._kin.parent_joint[self.link_index[link]]
        return None if i < 0 else self.joints[i]

    def child_joints(self, link: str) -> tuple[Joint, ...]:
        """Joints whose parent is `link`."""
        return tuple(j for j in self.joints if j.parent == link)

    def path_joints(self, link: str) -> tuple[int, ...]:
        """Indices of the joints from the root down to `link`, root first."""
        out: list[int] = []
        pj = self._kin.parent_joint
        i = pj[self.link_index[link]]
        while i >= 0:
            out.append(i)
            i = pj[self.link_index[self.joints[i].parent]]
        return tuple(reversed(out))

    def subtree_links(self, link: str) -> tuple[str, ...]:
        """`link` and every link below it."""
        out = [link]
        k = 0
        while k < len(out):
            out.extend(j.child for j in self.joints if j.parent == out[k])
            k += 1
        return tuple(out)

    def mimic_root(self, joint_name: str) -> str | None:
        """The actuated joint a joint finally follows (itself if actuated; None if fixed/passive)."""
        j = self.joint(joint_name)
        seen = 0
        while True:
            if j.passive or j.type == "fixed":
                return None
            if j.mimic is None:
                return j.name
            j = self.joint(j.mimic.joint)
            seen += 1
            if seen > len(self.joints):  # pragma: no cover - builder rejects cycles
                raise ValueError("mimic cycle")

    # ------------------------------------------------------------------------- couplings
    def _as_batch(self, qa: ArrayLike) -> np.ndarray:
        q = np.asarray(qa, dtype=float)
        if q.ndim == 1:
            q = q[None, :]
        if q.shape[-1] != self.n_actuators:
            raise ValueError(f"expected {self.n_actuators} actuator values, got {q.shape[-1]}")
        return q

    def _couple(self, qa_in: ArrayLike, with_derivative: bool) -> tuple[np.ndarray, np.ndarray | None]:
        qa = self._as_batch(qa_in)
        n = qa.shape[0]
        nj = len(self.joints)
        q = np.zeros((n, nj))
        T = np.zeros((n, nj, self.n_actuators)) if with_derivative else None
        clamp_linear = bool(self.options.get("clamp_linear_mimics", False))
        act = self.actuator_index
        for i in self._kin.coupling_order:
            j = self.joints[i]
            if j.type == "fixed":
                continue
            if j.passive:
                q[:, i] = j.rest
                continue
            if j.mimic is None:
                a = act[j.name]
                q[:, i] = qa[:, a]
                if T is not None:
                    T[:, i, a] = 1.0
                continue
            src = self.joint_index[j.mimic.joint]
            x = q[:, src]
            if j.mimic.expression is not None:  # the value path skips the derivative (about half the cost)
                v, d = j.mimic.expression.value_and_derivative(x) if T is not None else (j.mimic.expression(x), x)
                clamp = True
            else:
                v = j.mimic.multiplier * x + j.mimic.offset
                d = np.full_like(x, j.mimic.multiplier)
                clamp = clamp_linear
            if clamp:
                lo, hi = self._limits(j)
                if T is not None:
                    d = np.where((v >= lo) & (v <= hi), d, 0.0)
                v = np.clip(v, lo, hi)
            q[:, i] = v
            if T is not None:
                T[:, i, :] = d[:, None] * T[:, src, :]
        return q, T

    def joint_positions(self, qa: ArrayLike) -> np.ndarray:
        """Actuator vectors (N, na) → all joint positions (N, nj): couplings resolved, clamped."""
        return self._couple(qa, with_derivative=False)[0]

    def transmission(self, qa: ArrayLike) -> np.ndarray:
        """T = ∂q_joints/∂q_actuators (N, nj, na), exact through every coupling (0 where clamped)."""
        T = self._couple(qa, with_derivative=True)[1]
        assert T is not None
        return T

    # ------------------------------------------------------------------------ kinematics
    def fk_joints(self, q: ArrayLike) -> np.ndarray:
        """Joint positions (N, nj) → link poses in the root frame (N, n_links, 4, 4)."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            q = q[None, :]
        n = q.shape[0]
        kin = self._kin
        poses: list[np.ndarray | None] = [None] * len(self.links)
        poses[0] = np.broadcast_to(np.eye(4), (n, 4, 4))
        origins, axes = kin.origins, kin.axes
        rot = _all_rotations(kin.rodrigues, q)  # (N, nj, 3, 3): every joint's Rodrigues rotation at once
        for i, j in enumerate(self.joints):
            parent = poses[kin.parent_link[i]]
            assert parent is not None
            # (N,4,4) @ constant (4,4) as one (4N,4) @ (4,4) product: ~5x faster than a stacked matmul
            base = (parent.reshape(-1, 4) @ origins[i]).reshape(n, 4, 4)
            if j.type == "fixed":
                poses[kin.child_link[i]] = base
                continue
            child = base.copy()
            if j.type == "prismatic":
                child[:, :3, 3] += (base[:, :3, :3] @ axes[i]) * q[:, i, None]
            else:
                child[:, :3, :3] = base[:, :3, :3] @ rot[:, i]
            poses[kin.child_link[i]] = child
        done = [p for p in poses if p is not None]
        assert len(done) == len(poses), "every link is reached from the root"
        return np.stack(done, axis=1)

    def fk(self, qa: ArrayLike) -> np.ndarray:
        """Actuator vectors (N, na) → link poses in the root frame (N, n_links, 4, 4)."""
        return self.fk_joints(self.joint_positions(qa))

    def joint_point_jacobian(self, q: ArrayLike, link: str, point: ArrayLike = (0.0, 0.0, 0.0)) -> np.ndarray:
        """Geometric Jacobian (N, 3, nj) of a point fixed in `link` w.r.t. every joint position."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 1:
            q = q[None, :]
        poses = self.fk_joints(q)
        return self._point_jac(poses, link, point)[1]

    def _point_jac(self, poses: np.ndarray, link: str, point: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        kin = self._kin
        n = poses.shape[0]
        T_link = poses[:, self.link_index[link]]
        p = T_link[:, :3, :3] @ np.asarray(point, dtype=float) + T_link[:, :3, 3]
        J = np.zeros((n, 3, len(self.joints)))
        for i in self.path_joints(link):
            j = self.joints[i]
            if j.type == "fixed":
                continue
            Tc = poses[:, kin.child_link[i]]
            axis_w = Tc[:, :3, :3] @ kin.axes[i]
            if j.type == "prismatic":
                J[:, :, i] = axis_w
            else:
                J[:, :, i] = np.cross(axis_w, p - Tc[:, :3, 3])
        return p, J

    def point_jacobian(self, qa: ArrayLike, link: str, point: ArrayLike = (0.0, 0.0, 0.0)
                       ) -> tuple[np.ndarray, np.ndarray]:
        """Position (N, 3) and Jacobian (N, 3, na) of a point fixed in `link` w.r.t. the actuators."""
        q, T = self._couple(qa, with_derivative=True)
        assert T is not None
        p, Jq = self._point_jac(self.fk_joints(q), link, point)
        return p, Jq @ T

    def contact_points(self, qa: ArrayLike, finger: str | Finger) -> np.ndarray:
        """The finger's planning point (tip frame + offset) in the root frame, (N, 3)."""
        f = finger if isinstance(finger, Finger) else self.finger(finger)
        poses = self.fk(qa)[:, self.link_index[f.contact_link]]
        return poses[:, :3, :3] @ f.contact_offset + poses[:, :3, 3]


def _rodrigues_terms(axis: np.ndarray) -> np.ndarray:
    """(3, 9): the identity, the cross-product matrix K of a unit axis and K², each flattened."""
    x, y, z = axis
    K = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.stack([np.eye(3).ravel(), K.ravel(), (K @ K).ravel()])


def _all_rotations(terms: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(N, nj, 3, 3) Rodrigues rotations I + sin q·K + (1 − cos q)·K² of every joint (`terms` (nj, 3, 9))
    at joint positions q (N, nj), in one broadcast (the same operations per entry, so the same bits)."""
    s = np.sin(q)[:, :, None]
    c = (1.0 - np.cos(q))[:, :, None]
    return (terms[:, 0] + s * terms[:, 1] + c * terms[:, 2]).reshape(q.shape[0], q.shape[1], 3, 3)

