"""The native YAML hand profile (`eegrasp/profile@1`), read into frozen dataclasses with `eegrasp.validate`.

A profile is either self-contained (`kinematics: {root, links, joints}`) or references a URDF or
xacro file (`kinematics: {urdf|xacro, srdf, packages, xacro_args}`), and adds the hand's
planning data: fingers, opposing finger, actuators (order, stiffness, torque limits), friction.
The format is documented in docs/profiles.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from eegrasp import validate
from eegrasp.errors import InputError
from eegrasp.hand.build import (
    ActuatorSpec,
    FingerSpec,
    HandSpec,
    RawJoint,
    RawLink,
    RawModel,
    RawShape,
)
from eegrasp.hand.model import JOINT_TYPES, JointType
from eegrasp.validate import Raw

Vec3 = tuple[float, float, float]
FingerGroups = Literal["end_effector", "all"]
SCHEMA = "eegrasp/profile@1"
FIX = "see docs/profiles.md for the format"
ZERO: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Origin:
    """A transform from the parent frame: xyz (m) and URDF roll-pitch-yaw (rad)."""

    xyz: Vec3 = ZERO
    rpy: Vec3 = ZERO


@dataclass(frozen=True)
class ShapeDoc:
    """One collision solid: box (full extents), cylinder (radius, length along z), sphere (radius) or mesh."""

    kind: Literal["box", "cylinder", "sphere", "mesh"]
    size: tuple[float, ...] = ()
    file: str | None = None  # mesh file (relative to the profile, or package://)
    scale: Vec3 = (1.0, 1.0, 1.0)
    origin: Origin = Origin()


@dataclass(frozen=True)
class LinkDoc:
    """A link and its collision geometry."""

    name: str
    collision: tuple[ShapeDoc, ...] = ()


@dataclass(frozen=True)
class LimitsDoc:
    """Joint limits: position (rad or m), velocity, effort."""

    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None


@dataclass(frozen=True)
class MimicDoc:
    """A coupling to another joint: linear (multiplier, offset) or a muParser expression in x."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0
    expression: str | None = None


@dataclass(frozen=True)
class JointDoc:
    """A joint: type, parent/child links, origin, axis, limits, optional mimic, passive, rest."""

    name: str
    type: JointType
    parent: str
    child: str
    origin: Origin = Origin()
    axis: Vec3 = (1.0, 0.0, 0.0)
    limits: LimitsDoc | None = None
    mimic: MimicDoc | None = None
    passive: bool = False
    rest: float | None = None


@dataclass(frozen=True)
class KinematicsDoc:
    """Either self-contained (root, links, joints) or a reference to a URDF/xacro/MJCF file."""

    root: str | None = None
    links: tuple[LinkDoc, ...] | None = None
    joints: tuple[JointDoc, ...] | None = None
    urdf: str | None = None
    xacro: str | None = None
    mjcf: str | None = None
    srdf: str | None = None
    packages: dict[str, str] = field(default_factory=dict)
    xacro_args: dict[str, str] = field(default_factory=dict)
    passive_joints: tuple[str, ...] = ()
    couplings: dict[str, MimicDoc] = field(default_factory=dict)  # joint → mimic, for a referenced URDF


@dataclass(frozen=True)
class ContactDoc:
    """The planning point of a finger: a link and an offset in its frame (m)."""

    link: str
    offset: Vec3 = ZERO


@dataclass(frozen=True)
class FingerDoc:
    """A finger: collision tip link, planning contact point, friction data."""

    name: str
    tip: str
    contact: ContactDoc | None = None
    friction: float | None = None
    torsion_friction: float | None = None
    force_limit: float | None = None


@dataclass(frozen=True)
class ActuatorDoc:
    """An actuator (motor joint) with its stiffness (N·m/rad) and torque limits (N·m)."""

    name: str
    stiffness: float | None = None
    torque_limit: float | None = None
    torque_peak: float | None = None
    max_current_ma: float | None = None


@dataclass(frozen=True)
class Defaults:
    """Values applied to every finger/actuator that does not set its own."""

    friction: float | None = None
    torsion_friction: float | None = None
    force_limit: float | None = None
    stiffness: float | None = None
    torque_limit: float | None = None
    torque_peak: float | None = None
    max_current_ma: float | None = None


@dataclass(frozen=True)
class Options:
    """Model options: linear-mimic clamping and the SRDF finger rule."""

    clamp_linear_mimics: bool = False
    finger_groups: FingerGroups = "end_effector"

    def as_dict(self) -> dict[str, bool | str]:
        """The options as `Hand.options` carries them."""
        return {"clamp_linear_mimics": self.clamp_linear_mimics, "finger_groups": self.finger_groups}


@dataclass(frozen=True)
class Profile:
    """The whole profile document, every field checked (types, shapes, finite numbers, known names)."""

    name: str
    kinematics: KinematicsDoc
    schema: str | None = None
    description: str | None = None
    fingers: tuple[FingerDoc, ...] | None = None
    opposing_finger: str | None = None
    actuators: tuple[ActuatorDoc, ...] | None = None
    defaults: Defaults = Defaults()
    motor_constants: dict[str, float] = field(default_factory=dict)
    options: Options = Options()


# ------------------------------------------------------------------------------ the reader
def _optional_numbers(file: Path, place: str, d: dict[str, Raw], names: tuple[str, ...]) -> dict[str, float | None]:
    """Each named field: None when absent or null, else a finite number."""
    return {n: validate.optional_number(file, f"{place}{n}", d.get(n)) for n in names}


def _vec3(file: Path, place: str, d: dict[str, Raw], key: str, default: Vec3) -> Vec3:
    """Three finite numbers, or `default` when the field is absent."""
    if key not in d:
        return default
    x, y, z = validate.vector(file, f"{place}{key}", d[key], 3)
    return (x, y, z)


def _origin(file: Path, place: str, value: Raw) -> Origin:
    d = validate.record(file, place, value, ("xyz", "rpy"))
    return Origin(_vec3(file, f"{place}.", d, "xyz", ZERO), _vec3(file, f"{place}.", d, "rpy", ZERO))


SHAPE_FIELDS = {"box": ("size",), "cylinder": ("radius", "length"), "sphere": ("radius",), "mesh": ("file", "scale")}


def _shape(file: Path, place: str, value: Raw) -> ShapeDoc:
    d = validate.record(file, place, value, (*SHAPE_FIELDS, "origin"))
    kinds = [k for k in SHAPE_FIELDS if d.get(k) is not None]
    if len(kinds) != 1:
        raise InputError.at(file, place, "give exactly one of box, cylinder, sphere, mesh "
                            f"(got {sorted(kinds) or 'none'})", FIX)
    kind = kinds[0]
    sp = f"{place}.{kind}"
    required = tuple(f for f in SHAPE_FIELDS[kind] if f != "scale")
    s = validate.record(file, sp, d[kind], SHAPE_FIELDS[kind], required)
    origin = _origin(file, f"{place}.origin", d["origin"]) if d.get("origin") is not None else Origin()
    if kind == "box":
        return ShapeDoc("box", validate.vector(file, f"{sp}.size", s["size"], 3), origin=origin)
    if kind == "cylinder":
        return ShapeDoc("cylinder", (validate.number(file, f"{sp}.radius", s["radius"]),
                                     validate.number(file, f"{sp}.length", s["length"])), origin=origin)
    if kind == "sphere":
        return ShapeDoc("sphere", (validate.number(file, f"{sp}.radius", s["radius"]),), origin=origin)
    return ShapeDoc("mesh", file=validate.text(file, f"{sp}.file", s["file"], "a file name"),
                    scale=_vec3(file, f"{sp}.", s, "scale", (1.0, 1.0, 1.0)), origin=origin)


def _link(file: Path, place: str, value: Raw) -> LinkDoc:
    d = validate.record(file, place, value, ("name", "collision"), ("name",))
    shapes = validate.items(file, f"{place}.collision", d.get("collision") or [])
    return LinkDoc(validate.text(file, f"{place}.name", d["name"], "a link name"),
                   tuple(_shape(file, f"{place}.collision[{k}]", s) for k, s in enumerate(shapes)))


def _mimic(file: Path, place: str, value: Raw) -> MimicDoc:
    d = validate.record(file, place, value, ("joint", "multiplier", "offset", "expression"), ("joint",))
    return MimicDoc(joint=validate.text(file, f"{place}.joint", d["joint"], "a joint name"),
                    multiplier=validate.number(file, f"{place}.multiplier", d.get("multiplier", 1.0)),
                    offset=validate.number(file, f"{place}.offset", d.get("offset", 0.0)),
                    expression=validate.optional_text(file, f"{place}.expression", d.get("expression")))


JOINT_FIELDS = ("name", "type", "parent", "child", "origin", "axis", "limits", "mimic", "passive", "rest")


def _joint(file: Path, place: str, value: Raw) -> JointDoc:
    d = validate.record(file, place, value, JOINT_FIELDS, ("name", "type", "parent", "child"))
    limits = None
    if d.get("limits") is not None:
        lim = validate.record(file, f"{place}.limits", d["limits"], ("lower", "upper", "velocity", "effort"))
        limits = LimitsDoc(**_optional_numbers(file, f"{place}.limits.", lim, ("lower", "upper", "velocity",
                                                                                "effort")))
    return JointDoc(
        name=validate.text(file, f"{place}.name", d["name"], "a joint name"),
        type=validate.choice(file, f"{place}.type", d["type"], {t: t for t in JOINT_TYPES}, "joint type"),
        parent=validate.text(file, f"{place}.parent", d["parent"], "a link name"),
        child=validate.text(file, f"{place}.child", d["child"], "a link name"),
        origin=_origin(file, f"{place}.origin", d["origin"]) if d.get("origin") is not None else Origin(),
        axis=_vec3(file, f"{place}.", d, "axis", (1.0, 0.0, 0.0)), limits=limits,
        mimic=_mimic(file, f"{place}.mimic", d["mimic"]) if d.get("mimic") is not None else None,
        passive=validate.flag(file, f"{place}.passive", d.get("passive", False)),
        rest=validate.optional_number(file, f"{place}.rest", d.get("rest")))


KINEMATICS_FIELDS = ("root", "links", "joints", "urdf", "xacro", "mjcf", "srdf", "packages", "xacro_args",
                     "passive_joints", "couplings")


def _listed(file: Path, place: str, value: Raw) -> list[tuple[str, Raw]]:
    """(place of item i, item) for a YAML list."""
    return [(f"{place}[{i}]", v) for i, v in enumerate(validate.items(file, place, value))]


def _kinematics(file: Path, value: Raw) -> KinematicsDoc:
    d = validate.record(file, "kinematics", value, KINEMATICS_FIELDS)
    refs = {k: validate.optional_text(file, f"kinematics.{k}", d.get(k), "a path") for k in ("urdf", "xacro", "mjcf",
                                                                                            "srdf")}
    links = joints = None
    if d.get("links") is not None:
        links = tuple(_link(file, p, v) for p, v in _listed(file, "kinematics.links", d["links"]))
    if d.get("joints") is not None:
        joints = tuple(_joint(file, p, v) for p, v in _listed(file, "kinematics.joints", d["joints"]))
    couplings = validate.mapping(file, "kinematics.couplings", d.get("couplings") or {})
    kin = KinematicsDoc(
        root=validate.optional_text(file, "kinematics.root", d.get("root"), "a link name"), links=links,
        joints=joints, **refs,
        packages=validate.text_map(file, "kinematics.packages", d.get("packages") or {}),
        xacro_args=validate.text_map(file, "kinematics.xacro_args", d.get("xacro_args") or {}),
        passive_joints=validate.text_list(file, "kinematics.passive_joints", d.get("passive_joints") or []),
        couplings={validate.text(file, "kinematics.couplings", k, "a joint name"):
                   _mimic(file, f"kinematics.couplings.{k}", m) for k, m in couplings.items()})
    _one_source(file, kin)
    return kin


def _one_source(file: Path, kin: KinematicsDoc) -> None:
    """Self-contained (links and joints) or exactly one referenced file, never both."""
    inline = kin.links is not None or kin.joints is not None
    refs = [k for k in ("urdf", "xacro", "mjcf") if getattr(kin, k) is not None]
    problem = None
    if inline and refs:
        problem = "give either links/joints or a urdf/xacro/mjcf reference, not both"
    elif len(refs) > 1:
        problem = "give only one of urdf, xacro, mjcf"
    elif not inline and not refs:
        problem = "give links and joints, or urdf: / xacro: / mjcf: with a path"
    elif inline and (kin.links is None or kin.joints is None):
        problem = "a self-contained profile needs both links and joints"
    elif inline and kin.couplings:
        problem = "couplings: is for a referenced urdf/xacro; inline joints take mimic:"
    if problem is not None:
        raise InputError.at(file, "kinematics", problem, FIX)


FINGER_DATA = ("friction", "torsion_friction", "force_limit")
ACTUATOR_DATA = ("stiffness", "torque_limit", "torque_peak", "max_current_ma")


def _finger(file: Path, place: str, value: Raw) -> FingerDoc:
    d = validate.record(file, place, value, ("name", "tip", "contact", *FINGER_DATA), ("name", "tip"))
    contact = None
    if d.get("contact") is not None:
        c = validate.record(file, f"{place}.contact", d["contact"], ("link", "offset"), ("link",))
        contact = ContactDoc(validate.text(file, f"{place}.contact.link", c["link"], "a link name"),
                             _vec3(file, f"{place}.contact.", c, "offset", ZERO))
    return FingerDoc(name=validate.text(file, f"{place}.name", d["name"], "a finger name"),
                     tip=validate.text(file, f"{place}.tip", d["tip"], "a link name"), contact=contact,
                     **_optional_numbers(file, f"{place}.", d, FINGER_DATA))


def _actuator(file: Path, place: str, value: Raw) -> ActuatorDoc:
    d = validate.record(file, place, value, ("name", *ACTUATOR_DATA), ("name",))
    return ActuatorDoc(name=validate.text(file, f"{place}.name", d["name"], "a joint name"),
                       **_optional_numbers(file, f"{place}.", d, ACTUATOR_DATA))


def _options(file: Path, value: Raw) -> Options:
    d = validate.record(file, "options", value, ("clamp_linear_mimics", "finger_groups"))
    groups: dict[str, FingerGroups] = {"end_effector": "end_effector", "all": "all"}
    return Options(validate.flag(file, "options.clamp_linear_mimics", d.get("clamp_linear_mimics", False)),
                   validate.choice(file, "options.finger_groups", d.get("finger_groups", "end_effector"), groups,
                                   "finger rule"))


PROFILE_FIELDS = ("schema", "name", "description", "kinematics", "fingers", "opposing_finger", "actuators",
                  "defaults", "motor_constants", "options")


def parse_profile(data: Raw, file: Path) -> Profile:
    """Validate a loaded YAML document as a profile (one-line exit-2 error naming the field and the fix)."""
    if not isinstance(data, dict):
        raise InputError.at(file, None, "a profile must be a YAML mapping", "see docs/profiles.md")
    d = validate.record(file, "", data, PROFILE_FIELDS, ("name", "kinematics"))
    schema = validate.optional_text(file, "schema", d.get("schema"), "a schema name")
    if schema is not None and schema != SCHEMA:
        raise InputError.at(file, "schema", f"unknown schema {schema!r}; this eegrasp reads {SCHEMA}", FIX)
    name = validate.text(file, "name", d["name"], "a hand name")
    description = validate.optional_text(file, "description", d.get("description"))
    kinematics = _kinematics(file, d["kinematics"])
    fingers = actuators = None
    if d.get("fingers") is not None:
        fingers = tuple(_finger(file, p, v) for p, v in _listed(file, "fingers", d["fingers"]))
    if d.get("actuators") is not None:
        actuators = tuple(_actuator(file, p, v) for p, v in _listed(file, "actuators", d["actuators"]))
    defaults = validate.record(file, "defaults", d.get("defaults") or {}, (*FINGER_DATA, *ACTUATOR_DATA))
    constants = validate.mapping(file, "motor_constants", d.get("motor_constants") or {})
    return Profile(
        name=name, kinematics=kinematics, schema=schema, description=description, fingers=fingers,
        opposing_finger=validate.optional_text(file, "opposing_finger", d.get("opposing_finger"), "a finger name"),
        actuators=actuators, defaults=Defaults(**_optional_numbers(file, "defaults.", defaults,
                                                                   (*FINGER_DATA, *ACTUATOR_DATA))),
        motor_constants={validate.text(file, "motor_constants", k, "a constant's name"):
                         validate.number(file, f"motor_constants.{k}", v) for k, v in constants.items()},
        options=_options(file, d["options"]) if d.get("options") is not None else Options())


def inline_raw(prof: Profile, file: Path) -> RawModel:
    """The self-contained kinematics of a profile as a `RawModel`."""
    kin = prof.kinematics
    assert kin.links is not None and kin.joints is not None
    links = []
    for i, ln in enumerate(kin.links):
        shapes = []
        for k, s in enumerate(ln.collision):
            sp = f"kinematics.links[{i}].collision[{k}]"
            o = s.origin
            if s.kind == "mesh":
                shapes.append(RawShape("mesh", sp, o.xyz, o.rpy, uri=s.file, scale=s.scale))
            else:
                shapes.append(RawShape(s.kind, sp, o.xyz, o.rpy, size=s.size))
        links.append(RawLink(ln.name, f"kinematics.links[{i}] ({ln.name})", shapes))
    joints = []
    passive = set(kin.passive_joints)
    for i, j in enumerate(kin.joints):
        lim = j.limits or LimitsDoc()
        m = j.mimic
        joints.append(RawJoint(
            name=j.name, type=j.type, parent=j.parent, child=j.child, place=f"kinematics.joints[{i}] ({j.name})",
            xyz=j.origin.xyz, rpy=j.origin.rpy, axis=j.axis, lower=lim.lower, upper=lim.upper,
            velocity=lim.velocity, effort=lim.effort, mimic_joint=m.joint if m else None,
            multiplier=m.multiplier if m else 1.0, offset=m.offset if m else 0.0,
            expression=m.expression if m else None, passive=j.passive or j.name in passive, rest=j.rest,
        ))
    return RawModel(name=prof.name, file=file, links=links, joints=joints, base_dir=file.parent,
                    packages={k: (file.parent / v) for k, v in kin.packages.items()}, root=kin.root,
                    sources=[str(file)])


def profile_spec(prof: Profile, file: Path) -> HandSpec:
    """Fingers, actuators, options and defaults of a profile (fingers may be empty → SRDF)."""
    d = prof.defaults
    fingers = []
    for i, f in enumerate(prof.fingers or []):
        fingers.append(FingerSpec(
            name=f.name, tip=f.tip, place=f"fingers[{i}] ({f.name})",
            contact_link=f.contact.link if f.contact else None,
            contact_offset=f.contact.offset if f.contact else (0.0, 0.0, 0.0),
            friction=f.friction if f.friction is not None else d.friction,
            torsion_friction=f.torsion_friction if f.torsion_friction is not None else d.torsion_friction,
            force_limit=f.force_limit if f.force_limit is not None else d.force_limit,
        ))
    actuators = None
    if prof.actuators is not None:
        actuators = [ActuatorSpec(name=a.name, place=f"actuators[{i}] ({a.name})", stiffness=a.stiffness,
                                  torque_limit=a.torque_limit, torque_peak=a.torque_peak,
                                  max_current_ma=a.max_current_ma) for i, a in enumerate(prof.actuators)]
    # filled into every actuator's unset values when the hand is built (hand/build.py)
    defaults = ActuatorSpec(name="", place="defaults", stiffness=d.stiffness, torque_limit=d.torque_limit,
                            torque_peak=d.torque_peak, max_current_ma=d.max_current_ma)
    return HandSpec(fingers=fingers, fingers_file=file, actuators=actuators, actuators_file=file,
                    actuator_defaults=defaults,
                    opposing_finger=prof.opposing_finger, options=prof.options.as_dict(),
                    motor_constants=dict(prof.motor_constants), name=prof.name, source=str(file))
