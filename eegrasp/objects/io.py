"""Object YAML reader: a superquadric with a pose in the palm frame, its load, validated to SI units.

Two layouts are accepted (docs/objects.md): the structured one (`superquadric:` + `pose:`) and the
paper's compact `lambda: [a1, a2, a3, e1, e2, px, py, pz, phi, theta, psi]` with its units stated
in `lambda_units:`. Every problem raises `InputError` (exit 2) with one line naming the file, the
field and the fix.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from eegrasp import rotations, validate
from eegrasp.constants import GRAVITY, MAX_FRICTION, ROTATION_TOL
from eegrasp.errors import InputError
from eegrasp.objects.superquadric import Superquadric
from eegrasp.textfile import load_yaml
from eegrasp.vec import vec3

if TYPE_CHECKING:
    from eegrasp.validate import Raw

MAX_BYTES = 1_000_000  # an object file is a few hundred bytes; refuse anything this large
LENGTH_UNITS = {"m": 1.0, "cm": 0.01, "mm": 0.001}
ANGLE_UNITS = {"deg": math.pi / 180.0, "rad": 1.0}
CONVENTION_ALIASES = {"zyz": "ZYZ", "rpy": "xyz"}  # zyz: intrinsic Z-Y'-Z'' (IIT); rpy: URDF
STANDARD_GRAVITY = GRAVITY  # m/s² (eegrasp.constants)
# loads far beyond any hand (a 1,000 t object, 100 g, a MN push) are input errors, not plans whose
# residuals overflow: 1e154 kg used to end in an internal error (inf in the plan)
MAX_MASS = 1e6  # kg
MAX_GRAVITY = 1e3  # m/s² per component
MAX_WRENCH = 1e6  # N and N·m per component
TOP_KEYS = (
    "name",
    "superquadric",
    "pose",
    "lambda",
    "lambda_units",
    "lambda_convention",
    "mass",
    "gravity",
    "wrench",
    "friction",
    "description",
)
SQ_KEYS = ("size", "exponents", "unit")
POSE_KEYS = ("position", "unit", "rotation")
ROT_KEYS = ("euler", "unit", "convention", "matrix", "quaternion", "order")
LAMBDA_UNIT_KEYS = ("size", "position", "angles")
NONCONVEX = 2.0


@dataclass(frozen=True, eq=False)
class Pose:
    """An object pose in the palm frame: position (m), rotation (object → palm), and how it was given."""

    position: np.ndarray
    rotation: np.ndarray
    euler_deg: tuple[float, float, float]
    convention: str  # the scipy sequence the Euler angles are in ("ZYZ" for zyz, "xyz" for rpy, …)


@dataclass(frozen=True, eq=False)
class ObjectSpec:
    """A validated object: the superquadric, its load, and the pose record a plan reports."""

    superquadric: Superquadric
    mass: float | None = None
    gravity: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, -STANDARD_GRAVITY]))
    wrench: np.ndarray | None = None  # explicit external wrench (6,) at the centre, palm frame
    euler_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    euler_convention: str = "ZYZ"
    source: str = "<object>"
    warnings: tuple[str, ...] = ()
    friction: float | None = None  # pad–object μ; overrides the profile's finger friction

    @property
    def name(self) -> str:
        """The object's name."""
        return self.superquadric.name

    def external_wrench(self) -> np.ndarray:
        """The load to resist at the object centre (palm frame, N and N·m).

        The explicit `wrench` when given; otherwise the weight m·g (no torque about the centre);
        otherwise zero.
        """
        if self.wrench is not None:
            return np.array(self.wrench, dtype=float)
        if self.mass is not None:
            return np.concatenate([self.mass * np.asarray(self.gravity, dtype=float), np.zeros(3)])
        return np.zeros(6)

    def with_pose(self, pose: Pose) -> ObjectSpec:
        """The same object at another pose (the `--pose` override), re-checked against the palm."""
        sq = self.superquadric.with_pose(pose.position, pose.rotation)
        _check_above_palm(sq, self.source, "--pose")
        return ObjectSpec(
            sq,
            self.mass,
            self.gravity,
            self.wrench,
            pose.euler_deg,
            pose.convention,
            self.source,
            self.warnings,
            self.friction,
        )


# ------------------------------------------------------------------------------ YAML loading
def read_yaml(path: Path) -> Raw:
    """Read a small YAML file safely: size, encoding, duplicate keys and syntax become one-line InputErrors."""
    return load_yaml(path, "object file", max_bytes=MAX_BYTES)


def convention_sequence(src: object, place: str, value: Raw) -> str:
    """Map a convention name to a scipy Euler sequence: zyz → 'ZYZ', rpy → 'xyz', else as written."""
    if isinstance(value, str):
        if value in CONVENTION_ALIASES or value.lower() == "rpy":
            return CONVENTION_ALIASES[value.lower()]
        if re.fullmatch(r"[xyz]{3}|[XYZ]{3}", value) and value[0] != value[1] and value[1] != value[2]:
            return value
    raise InputError.at(
        src,
        place,
        f"unknown rotation convention {value!r}",
        "use zyz (intrinsic Z-Y-Z, the paper's), rpy (URDF roll-pitch-yaw) or a scipy "
        "sequence such as ZYX (intrinsic) or xyz (extrinsic)",
    )


def _check_rotation(src: object, place: str, R: np.ndarray) -> np.ndarray:
    """Require a proper rotation matrix (orthonormal within 1e-6, determinant +1)."""
    err = float(np.max(np.abs(R.T @ R - np.eye(3))))
    det = float(np.linalg.det(R))
    if err > ROTATION_TOL or det <= 0:
        what = "a reflection (determinant −1)" if det < 0 else f"not orthonormal (RᵀR − I up to {err:.2g})"
        raise InputError.at(
            src,
            place,
            f"matrix is not a rotation: {what}",
            "give a proper rotation matrix (orthonormal, determinant +1) with ≥ 7 digits",
        )
    return R


def _rotation(src: object, place: str, data: Raw) -> tuple[np.ndarray, tuple[float, float, float], str]:
    """Parse a rotation mapping: euler (+unit, convention), matrix, or quaternion (+order)."""
    rot = validate.mapping(src, place, data)
    validate.known_keys(src, place + ".", rot, ROT_KEYS)
    given = [k for k in ("euler", "matrix", "quaternion") if k in rot]
    if len(given) != 1:
        raise InputError.at(
            src,
            place,
            "give exactly one of euler, matrix, quaternion"
            + (f" (found {', '.join(given)})" if given else ""),
            "e.g. rotation: {euler: [90, -90, 0], unit: deg, convention: zyz}",
        )
    if given[0] == "euler":
        if "order" in rot:
            raise InputError.at(src, f"{place}.order", "only for a quaternion", "remove it")
        ang = np.array(validate.vector(src, f"{place}.euler", rot["euler"], 3))
        if "unit" not in rot:
            raise InputError.at(
                src, f"{place}.unit", "missing: Euler angles need their unit", "add unit: deg or rad"
            )
        scale = validate.choice(src, f"{place}.unit", rot["unit"], ANGLE_UNITS, "unit")
        if "convention" not in rot:
            raise InputError.at(
                src,
                f"{place}.convention",
                "missing: the Euler convention decides the pose",
                "add convention: zyz (the paper's) or rpy (URDF)",
            )
        seq = convention_sequence(src, f"{place}.convention", rot["convention"])
        R = rotations.from_euler(seq, ang * scale)
        return R, vec3(np.degrees(ang * scale)), seq
    for k in ("unit", "convention"):
        if k in rot:
            raise InputError.at(src, f"{place}.{k}", f"not used with {given[0]}", "remove it")
    if given[0] == "matrix":
        m = rot["matrix"]
        if "order" in rot:
            raise InputError.at(src, f"{place}.order", "only for a quaternion", "remove it")
        if not isinstance(m, (list, tuple)) or len(m) != 3:
            raise InputError.at(
                src, f"{place}.matrix", "expected 3 rows of 3 numbers", "write [[…], […], […]]"
            )
        R = np.stack([np.array(validate.vector(src, f"{place}.matrix[{i}]", row, 3)) for i, row in enumerate(m)])
        R = _check_rotation(src, f"{place}.matrix", R)
    else:
        q = np.array(validate.vector(src, f"{place}.quaternion", rot["quaternion"], 4))
        order = rot.get("order", "xyzw")
        if order not in ("xyzw", "wxyz"):
            raise InputError.at(
                src, f"{place}.order", f"unknown quaternion order {order!r}", "use xyzw or wxyz"
            )
        if order == "wxyz":
            q = np.roll(q, -1)
        nq = float(np.linalg.norm(q))
        if abs(nq - 1.0) > 1e-3:
            raise InputError.at(
                src,
                f"{place}.quaternion",
                f"not a unit quaternion (norm {nq:.6g})",
                "normalise it (a rotation quaternion has norm 1)",
            )
        R = rotations.from_quat(q / nq)
    eul = np.degrees(rotations.as_euler_zyz(R))  # gimbal lock (θ = 0 or π): the third angle is 0
    return R, vec3(eul), "ZYZ"


def _check_above_palm(sq: Superquadric, src: object, place: str) -> None:
    """Reject a pose whose solid reaches below the palm plane z = 0 of the palm frame."""
    low = sq.lowest_z()
    if low < -1e-9:
        raise InputError.at(
            src,
            place,
            f"pose puts the object inside the palm: its lowest point is at "
            f"z = {low * 1000:.1f} mm, below the palm plane z = 0",
            f"raise the object by at least {-low * 1000:.1f} mm (position z)",
        )


def _exponent_checks(src: object, place: str, eps: np.ndarray, start: int = 0) -> list[str]:
    """Exponents must be > 0; above 2 the shape is no longer convex (a warning)."""
    warnings: list[str] = []
    for i, e in enumerate(eps, start):
        if e <= 0:
            raise InputError.at(
                src,
                f"{place}[{i}]",
                f"exponent {e:g} must be > 0",
                "use 0.1 (box-like) … 1 (ellipsoid) … 2 (octahedron-like)",
            )
        if e > NONCONVEX:
            warnings.append(
                f"{src}: {place}[{i}] = {e:g} > 2: the superquadric is not convex "
                "(force closure and normals are still computed, but pinched shapes grasp badly)"
            )
    return warnings


def _sizes(src: object, place: str, a: np.ndarray) -> None:
    """Semi-axes must be > 0."""
    for i, v in enumerate(a):
        if v <= 0:
            raise InputError.at(
                src, f"{place}[{i}]", f"size {v:g} must be > 0", "give the positive semi-axis"
            )


@dataclass(frozen=True)
class _Geometry:
    """The superquadric part of an object file, in SI units, with the rotation as read."""

    a: np.ndarray
    eps: np.ndarray
    pos: np.ndarray
    R: np.ndarray
    euler: tuple[float, float, float]
    seq: str
    warnings: tuple[str, ...]


@dataclass(frozen=True)
class _Loads:
    """Mass, gravity, explicit wrench and friction of an object file (each optional)."""

    mass: float | None
    gravity: np.ndarray
    wrench: np.ndarray | None
    friction: float | None
    warnings: tuple[str, ...]


def _object_name(src: Path, data: dict[str, Raw]) -> str:
    """`name:` (default: the file stem), a non-empty string."""
    name = data.get("name", src.stem)
    if not isinstance(name, str) or not name.strip():
        raise InputError.at(src, "name", f"expected a non-empty string, got {name!r}", "write name: my_object")
    return name.strip()


def _lambda_form(src: Path, data: dict[str, Raw]) -> _Geometry:
    """The paper's compact form: `lambda` (11 numbers) with its `lambda_units` and convention."""
    lam = np.array(validate.vector(src, "lambda", data["lambda"], 11))
    if "lambda_units" not in data:
        raise InputError.at(src, "lambda_units", "missing: the compact form must state its units",
                            "add lambda_units: {size: cm, position: m, angles: deg} (the paper's)")
    lu = validate.mapping(src, "lambda_units", data["lambda_units"])
    validate.known_keys(src, "lambda_units.", lu, LAMBDA_UNIT_KEYS)
    for k in LAMBDA_UNIT_KEYS:
        if k not in lu:
            raise InputError.at(src, f"lambda_units.{k}", "missing",
                                "state it, e.g. size: cm, position: m, angles: deg")
    ls = validate.choice(src, "lambda_units.size", lu["size"], LENGTH_UNITS, "unit")
    lp = validate.choice(src, "lambda_units.position", lu["position"], LENGTH_UNITS, "unit")
    la = validate.choice(src, "lambda_units.angles", lu["angles"], ANGLE_UNITS, "unit")
    seq = convention_sequence(src, "lambda_convention", data.get("lambda_convention", "zyz"))
    _sizes(src, "lambda", lam[:3])
    warnings = _exponent_checks(src, "lambda", lam[3:5], start=3)
    return _Geometry(lam[:3] * ls, lam[3:5], lam[5:8] * lp, rotations.from_euler(seq, lam[8:11] * la),
                     vec3(np.degrees(lam[8:11] * la)), seq, tuple(warnings))


_SQ_FIX = {"size": "add size: [a1, a2, a3]", "exponents": "add exponents: [e1, e2]", "unit": "add unit: m, cm or mm"}


def _explicit_form(src: Path, data: dict[str, Raw], pose_given: bool) -> _Geometry:
    """`superquadric: {size, exponents, unit}` and `pose: {position, unit, rotation}`."""
    for k in ("lambda_units", "lambda_convention"):
        if k in data:
            raise InputError.at(src, k, "only used with lambda", "remove it or use the lambda form")
    if "superquadric" not in data:
        raise InputError.at(src, "superquadric", "missing",
                            "add superquadric: {size, exponents, unit} or the compact lambda form")
    sqd = validate.mapping(src, "superquadric", data["superquadric"])
    validate.known_keys(src, "superquadric.", sqd, SQ_KEYS)
    for k in SQ_KEYS:
        if k not in sqd:
            raise InputError.at(src, f"superquadric.{k}", "missing", _SQ_FIX[k])
    a = np.array(validate.vector(src, "superquadric.size", sqd["size"], 3))
    _sizes(src, "superquadric.size", a)
    eps = np.array(validate.vector(src, "superquadric.exponents", sqd["exponents"], 2))
    warnings = _exponent_checks(src, "superquadric.exponents", eps)
    a = a * validate.choice(src, "superquadric.unit", sqd["unit"], LENGTH_UNITS, "unit")
    if "pose" not in data and not pose_given:
        raise InputError.at(src, "pose", "missing: the object needs a pose in the palm frame",
                            "add pose: {position: [x, y, z], unit: m, rotation: {...}} or pass --pose")
    pd = validate.mapping(src, "pose", data.get("pose", {"position": [0, 0, 1], "unit": "m"}))
    validate.known_keys(src, "pose.", pd, POSE_KEYS)
    if "position" not in pd:
        raise InputError.at(src, "pose.position", "missing", "add position: [x, y, z]")
    pos = np.array(validate.vector(src, "pose.position", pd["position"], 3))
    if "unit" not in pd:
        raise InputError.at(src, "pose.unit", "missing: the position needs its unit", "add unit: m")
    pos = pos * validate.choice(src, "pose.unit", pd["unit"], LENGTH_UNITS, "unit")
    if "rotation" in pd:
        R, euler, seq = _rotation(src, "pose.rotation", pd["rotation"])
    else:
        R, euler, seq = np.eye(3), (0.0, 0.0, 0.0), "ZYZ"
    return _Geometry(a, eps, pos, R, euler, seq, tuple(warnings))


def bounded_components(src: object, place: str, v: tuple[float, ...], limit: float, unit: str) -> np.ndarray:
    """`v` as an array, refused when a component's magnitude exceeds `limit` (a load no hand holds)."""
    for i, x in enumerate(v):
        if abs(x) > limit:
            raise InputError.at(src, f"{place}[{i}]", f"{x:g} is out of range",
                                f"give components of magnitude ≤ {limit:g} ({unit})")
    return np.array(v)


def _loads(src: Path, data: dict[str, Raw]) -> _Loads:
    """`mass` (kg, > 0), `gravity` (3), `wrench` (6) and `friction` (0 < μ ≤ 10), each optional."""
    mass = None
    if "mass" in data and data["mass"] is not None:
        mass = validate.number(src, "mass", data["mass"])
        if mass <= 0:
            raise InputError.at(src, "mass", f"mass {mass:g} kg must be > 0", "give the mass in kg or remove it")
        if mass > MAX_MASS:
            raise InputError.at(src, "mass", f"mass {mass:g} kg is out of range",
                                f"give the mass in kg, at most {MAX_MASS:g}, or remove it")
    gravity = np.array([0.0, 0.0, -STANDARD_GRAVITY])
    if "gravity" in data:
        gravity = bounded_components(src, "gravity", validate.vector(src, "gravity", data["gravity"], 3),
                                     MAX_GRAVITY, "m/s²")
    wrench = None
    if "wrench" in data:
        wrench = bounded_components(src, "wrench", validate.vector(src, "wrench", data["wrench"], 6),
                                    MAX_WRENCH, "N, N·m")
    friction = None
    warnings: list[str] = []
    if "friction" in data:
        friction = validate.number(src, "friction", data["friction"])
        if not 0 < friction <= MAX_FRICTION:
            raise InputError.at(src, "friction", f"μ = {friction:g} is out of range",
                                f"give the pad–object friction coefficient, 0 < μ ≤ {MAX_FRICTION:g} (rubber on "
                                "steel: 0.5)")
        warnings.append(f"{src}: friction μ = {friction:g} (the object's) replaces the profile's finger friction")
    return _Loads(mass, gravity, wrench, friction, tuple(warnings))


def load_object(path: str | Path, pose_override: Pose | str | None = None) -> ObjectSpec:
    """Read and validate an object YAML file (optionally overriding its pose) into an ObjectSpec."""
    src = Path(path)
    data = validate.mapping(src, None, read_yaml(src))
    validate.known_keys(src, "", data, TOP_KEYS)
    name = _object_name(src, data)
    has_lambda = "lambda" in data
    if has_lambda and ("superquadric" in data or "pose" in data):
        raise InputError.at(src, "lambda", "give either lambda or superquadric + pose, not both", "remove one of them")
    geo = _lambda_form(src, data) if has_lambda else _explicit_form(src, data, pose_override is not None)
    loads = _loads(src, data)
    if "description" in data and not isinstance(data["description"], str):
        raise InputError.at(src, "description", "expected text", "write description: some words")
    sq = Superquadric(geo.a, geo.eps, geo.pos, geo.R, name)
    if pose_override is None:
        _check_above_palm(sq, src, "lambda" if has_lambda else "pose.position")
    spec = ObjectSpec(sq, loads.mass, loads.gravity, loads.wrench, geo.euler, geo.seq, str(src),
                      geo.warnings + loads.warnings, loads.friction)
    if pose_override is not None:
        pose = parse_pose(pose_override) if isinstance(pose_override, str) else pose_override
        spec = spec.with_pose(pose)
    return spec


def parse_pose(text: str, place: str = "--pose") -> Pose:
    """Parse the CLI override "px,py,pz,phi,theta,psi[,convention]" (metres, degrees; default zyz)."""
    parts = [p.strip() for p in str(text).split(",")]
    fix = (
        'write --pose "px,py,pz,phi,theta,psi[,convention]" in metres and degrees, '
        'e.g. "0.01,0,0.22,90,-90,0,zyz"'
    )
    if len(parts) not in (6, 7):
        raise InputError.at(
            place, repr(text), f"expected 6 numbers and an optional convention, got {len(parts)} items", fix
        )
    vals = validate.vector(place, repr(text), parts[:6], 6, text=True, fix=fix)
    seq = convention_sequence(place, repr(text), parts[6] if len(parts) == 7 else "zyz")
    R = rotations.from_euler(seq, np.radians(vals[3:]))
    return Pose(np.array(vals[:3]), R, (vals[3], vals[4], vals[5]), seq)
