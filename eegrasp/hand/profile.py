"""The native YAML hand profile (`eegrasp/profile@1`), validated with pydantic.

A profile is either self-contained (`kinematics: {root, links, joints}`) or references a URDF or
xacro file (`kinematics: {urdf|xacro, srdf, packages, xacro_args}`), and adds the hand's
planning data: fingers, opposing finger, actuators (order, stiffness, torque limits), friction.
The format is documented in docs/profiles.md.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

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
    nearest,
)

Vec3 = tuple[float, float, float]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class OriginM(_Strict):
    """A transform from the parent frame: xyz (m) and URDF roll-pitch-yaw (rad)."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)


class BoxM(_Strict):
    """Box with full extents along x, y, z (m)."""

    size: Vec3


class CylinderM(_Strict):
    """Cylinder along z: radius and length (m)."""

    radius: float
    length: float


class SphereM(_Strict):
    """Sphere: radius (m)."""

    radius: float


class MeshM(_Strict):
    """Mesh file (STL, DAE, OBJ; relative to the profile or package://) with a URDF-style scale."""

    file: str
    scale: Vec3 = (1.0, 1.0, 1.0)


class ShapeM(_Strict):
    """One collision solid: exactly one of box, cylinder, sphere, mesh, plus an origin."""

    box: BoxM | None = None
    cylinder: CylinderM | None = None
    sphere: SphereM | None = None
    mesh: MeshM | None = None
    origin: OriginM = OriginM()

    @model_validator(mode="after")
    def _one_kind(self) -> ShapeM:
        kinds = [k for k in ("box", "cylinder", "sphere", "mesh") if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise ValueError(f"give exactly one of box, cylinder, sphere, mesh (got {kinds or 'none'})")
        return self


class LinkM(_Strict):
    """A link and its collision geometry."""

    name: str
    collision: list[ShapeM] = []


class LimitsM(_Strict):
    """Joint limits: position (rad or m), velocity, effort."""

    lower: float | None = None
    upper: float | None = None
    velocity: float | None = None
    effort: float | None = None


class MimicM(_Strict):
    """A coupling to another joint: linear (multiplier, offset) or a muParser expression in x."""

    joint: str
    multiplier: float = 1.0
    offset: float = 0.0
    expression: str | None = None


class JointM(_Strict):
    """A joint: type, parent/child links, origin, axis, limits, optional mimic, passive, rest."""

    name: str
    type: Literal["revolute", "continuous", "prismatic", "fixed"]
    parent: str
    child: str
    origin: OriginM = OriginM()
    axis: Vec3 = (1.0, 0.0, 0.0)
    limits: LimitsM | None = None
    mimic: MimicM | None = None
    passive: bool = False
    rest: float | None = None


class KinematicsM(_Strict):
    """Either self-contained (root, links, joints) or a reference to a URDF/xacro file."""

    root: str | None = None
    links: list[LinkM] | None = None
    joints: list[JointM] | None = None
    urdf: str | None = None
    xacro: str | None = None
    mjcf: str | None = None
    srdf: str | None = None
    packages: dict[str, str] = {}
    xacro_args: dict[str, str] = {}
    passive_joints: list[str] = []
    couplings: dict[str, MimicM] = {}  # joint → mimic, for a referenced URDF that lacks them

    @model_validator(mode="after")
    def _one_source(self) -> KinematicsM:
        inline = self.links is not None or self.joints is not None
        refs = [k for k in ("urdf", "xacro", "mjcf") if getattr(self, k) is not None]
        if inline and refs:
            raise ValueError("give either links/joints or a urdf/xacro/mjcf reference, not both")
        if len(refs) > 1:
            raise ValueError("give only one of urdf, xacro, mjcf")
        if not inline and not refs:
            raise ValueError("give links and joints, or urdf: / xacro: / mjcf: with a path")
        if inline and (self.links is None or self.joints is None):
            raise ValueError("a self-contained profile needs both links and joints")
        if inline and self.couplings:
            raise ValueError("couplings: is for a referenced urdf/xacro; inline joints take mimic:")
        return self


class ContactM(_Strict):
    """The planning point of a finger: a link and an offset in its frame (m)."""

    link: str
    offset: Vec3 = (0.0, 0.0, 0.0)


class FingerM(_Strict):
    """A finger: collision tip link, planning contact point, friction data."""

    name: str
    tip: str
    contact: ContactM | None = None
    friction: float | None = None
    torsion_friction: float | None = None
    force_limit: float | None = None


class ActuatorM(_Strict):
    """An actuator (motor joint) with its stiffness (N·m/rad) and torque limits (N·m)."""

    name: str
    stiffness: float | None = None
    torque_limit: float | None = None
    torque_peak: float | None = None
    max_current_ma: float | None = None


class DefaultsM(_Strict):
    """Values applied to every finger/actuator that does not set its own."""

    friction: float | None = None
    torsion_friction: float | None = None
    force_limit: float | None = None
    stiffness: float | None = None
    torque_limit: float | None = None
    torque_peak: float | None = None
    max_current_ma: float | None = None


class OptionsM(_Strict):
    """Model options: linear-mimic clamping and the SRDF finger rule."""

    clamp_linear_mimics: bool = False
    finger_groups: Literal["end_effector", "all"] = "end_effector"


class ProfileM(_Strict):
    """The whole profile document."""

    schema_: str | None = Field(default=None, alias="schema")
    name: str
    description: str | None = None
    kinematics: KinematicsM
    fingers: list[FingerM] | None = None
    opposing_finger: str | None = None
    actuators: list[ActuatorM] | None = None
    defaults: DefaultsM = DefaultsM()
    motor_constants: dict[str, float] = {}
    options: OptionsM = OptionsM()

    @field_validator("schema_")
    @classmethod
    def _schema(cls, v: str | None) -> str | None:
        if v is not None and v != "eegrasp/profile@1":
            raise ValueError(f"unknown schema {v!r}; this eegrasp reads eegrasp/profile@1")
        return v


def _loc(loc: tuple[Any, ...]) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + ("schema" if part == "schema_" else str(part))
    return out


def _model_at(loc: tuple[Any, ...]) -> type[BaseModel] | None:
    """The pydantic model class that owns the last key of `loc` (for name suggestions)."""
    import typing

    model: Any = ProfileM
    for part in loc[:-1]:
        if isinstance(part, int):
            continue
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            return None
        fld = model.model_fields.get("schema_" if part == "schema" else part)
        if fld is None:
            return None
        ann = fld.annotation
        for _ in range(4):  # unwrap Optional[list[X]] etc.
            args = [a for a in typing.get_args(ann) if a is not type(None)]
            if isinstance(ann, type) and issubclass(ann, BaseModel):
                break
            if not args:
                break
            ann = args[0] if not (len(args) == 2 and args[0] is str) else args[1]
        model = ann
    return model if isinstance(model, type) and issubclass(model, BaseModel) else None


def validation_error(file: Path, exc: ValidationError) -> InputError:
    """Turn the first pydantic error into a one-line InputError with a fix."""
    err = exc.errors()[0]
    loc = tuple(err.get("loc", ()))
    place = _loc(loc)
    kind = err.get("type", "")
    if kind == "extra_forbidden":
        model = _model_at(loc)
        fields = [("schema" if n == "schema_" else n) for n in (model.model_fields if model else {})]
        return InputError.at(file, place, f"unknown field {str(loc[-1])!r}", nearest(str(loc[-1]), fields))
    if kind == "missing":
        return InputError.at(file, place, "required field is missing", f"add {str(loc[-1])!r}")
    msg = err.get("msg", "invalid value").removeprefix("Value error, ")
    return InputError.at(file, place or None, msg, "see docs/profiles.md for the format")


def parse_profile(data: Any, file: Path) -> ProfileM:
    """Validate a loaded YAML document as a profile."""
    if not isinstance(data, dict):
        raise InputError.at(file, None, "a profile must be a YAML mapping", "see docs/profiles.md")
    try:
        prof = ProfileM.model_validate(data)
    except ValidationError as exc:
        raise validation_error(file, exc) from None
    validate.finite_tree(file, "", data)
    return prof


def inline_raw(prof: ProfileM, file: Path) -> RawModel:
    """The self-contained kinematics of a profile as a `RawModel`."""
    kin = prof.kinematics
    assert kin.links is not None and kin.joints is not None
    links = []
    for i, ln in enumerate(kin.links):
        shapes = []
        for k, s in enumerate(ln.collision):
            sp = f"kinematics.links[{i}].collision[{k}]"
            o = s.origin
            if s.box is not None:
                shapes.append(RawShape("box", sp, o.xyz, o.rpy, size=s.box.size))
            elif s.cylinder is not None:
                shapes.append(RawShape("cylinder", sp, o.xyz, o.rpy, size=(s.cylinder.radius, s.cylinder.length)))
            elif s.sphere is not None:
                shapes.append(RawShape("sphere", sp, o.xyz, o.rpy, size=(s.sphere.radius,)))
            elif s.mesh is not None:
                shapes.append(RawShape("mesh", sp, o.xyz, o.rpy, uri=s.mesh.file, scale=s.mesh.scale))
        links.append(RawLink(ln.name, f"kinematics.links[{i}] ({ln.name})", shapes))
    joints = []
    passive = set(kin.passive_joints)
    for i, j in enumerate(kin.joints):
        lim = j.limits or LimitsM()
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


def profile_spec(prof: ProfileM, file: Path) -> HandSpec:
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
        actuators = [ActuatorSpec(
            name=a.name, place=f"actuators[{i}] ({a.name})",
            stiffness=a.stiffness if a.stiffness is not None else d.stiffness,
            torque_limit=a.torque_limit if a.torque_limit is not None else d.torque_limit,
            torque_peak=a.torque_peak if a.torque_peak is not None else d.torque_peak,
            max_current_ma=a.max_current_ma if a.max_current_ma is not None else d.max_current_ma,
        ) for i, a in enumerate(prof.actuators)]
    return HandSpec(fingers=fingers, fingers_file=file, actuators=actuators, actuators_file=file,
                    opposing_finger=prof.opposing_finger, options=prof.options.model_dump(),
                    motor_constants=dict(prof.motor_constants), name=prof.name, source=str(file))
