"""What `eegrasp show` reads: a hand file, a plan, a search result (JSON Lines of plans) or a
simulation report; each turned into the typed view the scene builder draws, with one-line errors.

Only what a document holds is drawn. Fields are checked (shape, finiteness, counts bounded) before
anything is built, so a corrupted document is one exit-2 line and no output.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from eegrasp.errors import InputError

Kind = Literal["hand", "plan", "search", "sim"]
MAX_BYTES = 64 * 1024 * 1024  # a plan is ~20 kB; a search result of 1000 plans stays well below
MAX_GALLERY = 50  # entries a search gallery shows (best first)
MAX_CONTACTS = 64
MAX_POINTS = 100_000
HAND_SUFFIXES = (".yaml", ".yml", ".urdf", ".xacro", ".xml", ".mjcf")
FIX = "give a plan written by `eegrasp plan`"


@dataclass(frozen=True, eq=False)
class ShowContact:
    """One planned contact: finger, point, inward unit normal, friction μ, force by the finger (N)."""

    finger: str
    point: np.ndarray
    normal: np.ndarray
    friction: float
    force: np.ndarray


@dataclass(frozen=True, eq=False)
class ShowPlan:
    """The fields of an `eegrasp/plan@1` document that a scene draws."""

    source: str
    raw: dict[str, Any]
    status: str
    reason: str | None
    hand_name: str
    profile: str | None
    sha256: str | None
    motors: tuple[str, ...]
    object_name: str
    a: np.ndarray
    epsilon: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    contacts: tuple[ShowContact, ...]
    crossings: dict[str, np.ndarray]  # finger → (k, 3) crossing points
    postures: dict[str, np.ndarray]  # pregrasp / final when the plan has them
    samples: int
    seed: int
    cone_edges: int


@dataclass(frozen=True, eq=False)
class ShowSim:
    """A simulation report: the verdict, the fingers at release, the object's path, and its plan."""

    source: str
    raw: dict[str, Any]
    plan: ShowPlan
    held: bool
    held_under_gravity: bool
    at_release: np.ndarray | None
    path: np.ndarray | None  # (T, 3) object centre, palm frame


def numbers(src: object, place: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """Finite numbers of a fixed shape (−1: any length, bounded), else one exit-2 line naming the field."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    ok = arr is not None and arr.ndim == len(shape) and all(w in (-1, s) for w, s in zip(shape, arr.shape, strict=True))
    if not ok or arr is None or arr.size > MAX_POINTS * 3 or not np.all(np.isfinite(arr)):
        want = "x".join("N" if s == -1 else str(s) for s in shape)
        raise InputError.at(src, place, f"expected {want} finite numbers, got {json.dumps(value)[:60]}", FIX)
    return arr


def sub(doc: dict[str, Any], key: str) -> dict[str, Any]:
    """An optional sub-object (empty when absent or not an object)."""
    v = doc.get(key)
    return v if isinstance(v, dict) else {}


def _dict(src: object, doc: dict[str, Any], key: str) -> dict[str, Any]:
    """A required sub-object."""
    v = doc.get(key)
    if not isinstance(v, dict):
        raise InputError.at(src, key, "missing or not an object", FIX)
    return v


def _contacts(src: object, doc: dict[str, Any]) -> tuple[ShowContact, ...]:
    """The plan's contacts, each field checked."""
    raw = doc.get("contacts") or []
    if not isinstance(raw, list) or len(raw) > MAX_CONTACTS:
        raise InputError.at(src, "contacts", f"expected a list of at most {MAX_CONTACTS} contacts", FIX)
    out = []
    for i, c in enumerate(raw):
        if not isinstance(c, dict) or not isinstance(c.get("finger"), str):
            raise InputError.at(src, f"contacts[{i}]", "expected an object with a finger name", FIX)
        n = numbers(src, f"contacts[{i}].normal", c.get("normal"), (3,))
        if not 0.99 < float(np.linalg.norm(n)) < 1.01:
            raise InputError.at(src, f"contacts[{i}].normal", "not a unit vector", FIX)
        mu = float(numbers(src, f"contacts[{i}].friction", [c.get("friction")], (1,))[0])
        out.append(ShowContact(c["finger"], numbers(src, f"contacts[{i}].point", c.get("point"), (3,)), n, mu,
                               numbers(src, f"contacts[{i}].force", c.get("force"), (3,))))
    return tuple(out)


def _crossings(src: object, doc: dict[str, Any]) -> dict[str, np.ndarray]:
    """Every region's crossing points (the independent contact regions), per finger."""
    regions = doc.get("regions") or []
    if not isinstance(regions, list):
        raise InputError.at(src, "regions", "expected a list", FIX)
    out: dict[str, np.ndarray] = {}
    for i, r in enumerate(regions[:MAX_CONTACTS]):
        if not isinstance(r, dict) or not isinstance(r.get("finger"), str) or not isinstance(r.get("crossings", []),
                                                                                               list):
            raise InputError.at(src, f"regions[{i}]", "expected a finger name and a crossings list", FIX)
        pts = [numbers(src, f"regions[{i}].crossings[{k}].point", c.get("point") if isinstance(c, dict) else c, (3,))
               for k, c in enumerate(r.get("crossings", [])[:MAX_POINTS])]
        out[r["finger"]] = np.asarray(pts, float).reshape(-1, 3)
    return out


def _int(src: object, place: str, value: Any, default: int, lo: int, hi: int) -> int:
    """A bounded integer setting (the plan's default when absent)."""
    if value is None:
        return default
    if not isinstance(value, int) or isinstance(value, bool) or not lo <= value <= hi:
        raise InputError.at(src, place, f"expected an integer in [{lo}, {hi}], got {value!r}", FIX)
    return value


def plan_view(src: object, doc: dict[str, Any]) -> ShowPlan:
    """Check and collect the drawn fields of a parsed plan document."""
    status = doc.get("status")
    if status not in ("ok", "no_grasp"):
        raise InputError.at(src, "status", f"expected 'ok' or 'no_grasp', got {status!r}", FIX)
    hand, obj = _dict(src, doc, "hand"), _dict(src, doc, "object")
    motors = hand.get("motors")
    if not isinstance(motors, list) or not all(isinstance(m, str) for m in motors) or len(motors) > 256:
        raise InputError.at(src, "hand.motors", "expected the list of motor names", FIX)
    a = numbers(src, "object.a", obj.get("a"), (3,))
    eps = numbers(src, "object.epsilon", obj.get("epsilon"), (2,))
    if np.any(a <= 0) or np.any(eps <= 0):
        raise InputError.at(src, "object", "semi-axes and exponents must be positive", FIX)
    R = numbers(src, "object.rotation", obj.get("rotation"), (3, 3))
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0:
        raise InputError.at(src, "object.rotation", "not a rotation matrix", FIX)
    mot = sub(doc, "motors")
    postures = {k: numbers(src, f"motors.{k}", mot[k], (len(motors),)) for k in ("pregrasp", "final")
                if mot.get(k) is not None and status == "ok"}  # a no_grasp plan's motor vectors are zeros
    settings = sub(doc, "settings")
    sha = hand.get("sha256")
    return ShowPlan(
        source=str(src), raw=doc, status=status,
        reason=doc.get("reason") if isinstance(doc.get("reason"), str) else None,
        hand_name=str(hand.get("name", "hand")),
        profile=hand.get("profile") if isinstance(hand.get("profile"), str) else None,
        sha256=sha if isinstance(sha, str) else None, motors=tuple(motors), object_name=str(obj.get("name", "object")),
        a=a, epsilon=eps, position=numbers(src, "object.position", obj.get("position"), (3,)), rotation=R,
        contacts=_contacts(src, doc), crossings=_crossings(src, doc), postures=postures,
        samples=_int(src, "settings.samples_per_finger", settings.get("samples_per_finger"), 120, 2, 100_000),
        seed=_int(src, "settings.seed", settings.get("seed"), 0, 0, 2**63),
        cone_edges=_int(src, "settings.cone_edges", settings.get("cone_edges"), 8, 1, 360),
    )


def read_bytes(path: Path) -> bytes:
    """An input file's bytes, bounded in size, or one exit-2 line."""
    try:
        size = path.stat().st_size
        if size > MAX_BYTES:
            raise InputError.at(path, None, f"{size} bytes is larger than the {MAX_BYTES} bytes allowed", FIX)
        return path.read_bytes()
    except FileNotFoundError:
        raise InputError.at(path, None, "file not found", "check the path") from None
    except IsADirectoryError:
        raise InputError.at(path, None, "is a folder", "give a hand, plan, search result or report file") from None
    except OSError as exc:
        raise InputError.at(path, None, f"cannot read: {exc.strerror}", "check the path and permissions") from None


def detect_kind(path: Path, data: bytes) -> Kind:
    """What the input is: a hand file by its suffix, else by the JSON schema of its first document."""
    if path.suffix.lower() in HAND_SUFFIXES:
        return "hand"
    head = data.lstrip()[:1]
    if head != b"{":
        raise InputError.at(path, None, "neither a hand file (.yaml, .urdf, .xacro, .xml) nor a JSON document",
                            "give a hand, a plan, a search result (JSON Lines) or a simulation report")
    lines = [ln for ln in data.splitlines() if ln.strip()]
    first = lines[0] if lines else b""
    try:
        one = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError):
        one = None
    if one is None and len(lines) > 1:
        return "search"
    doc = one if isinstance(one, dict) else {}
    if doc.get("schema") == "eegrasp/sim@1":
        return "sim"
    del first
    return "plan"


def parse_plan(src: object, data: bytes | str) -> ShowPlan:
    """One plan document (bytes or text) → ShowPlan, through the shared plan parser."""
    from eegrasp.plan import parse_plan_document

    return plan_view(src, parse_plan_document(src, data))


def parse_search(path: Path, data: bytes) -> list[ShowPlan]:
    """JSON Lines of plan documents, best first (at most MAX_GALLERY shown)."""
    out: list[ShowPlan] = []
    for i, line in enumerate(data.splitlines()):
        if not line.strip():
            continue
        if len(out) == MAX_GALLERY:
            break
        out.append(parse_plan(f"{path}: line {i + 1}", line))
    if not out:
        raise InputError.at(path, None, "no plan documents", "give the JSON Lines `eegrasp search` writes")
    return out


def resolve_hand(plan: ShowPlan, base: Path, override: Path | None) -> tuple[Path | None, str | None]:
    """The plan's hand file (--hand, else hand.profile from the working folder, then the plan's folder),
    and a problem with it: missing, or its sha256 not the one the plan recorded (None when all is well)."""
    if override is not None:
        cands = [override]
    elif plan.profile:
        cands = [Path(plan.profile), base / plan.profile]
    else:
        return None, f"{plan.source}: hand.profile: the plan names no hand file (pass --hand FILE)"
    for cand in cands:
        if cand.is_file():
            if plan.sha256 and hashlib.sha256(read_bytes(cand)).hexdigest() != plan.sha256:
                return cand, (f"{cand}: differs from the hand file the plan was made with "
                              f"(sha256 {plan.sha256[:12]}…); the drawing may not match the plan")
            return cand, None
    return None, f"{plan.source}: hand.profile: hand file {cands[0]} not found (pass --hand FILE)"


def parse_sim(path: Path, data: bytes, plan_override: Path | None) -> ShowSim:
    """A simulation report and the plan it replayed (--plan, else its `plan` field, cwd then its folder)."""
    fix = "give a report written by `eegrasp simulate`"
    try:
        doc = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError.at(path, None, f"not valid JSON ({exc})", fix) from None
    if not isinstance(doc, dict):
        raise InputError.at(path, None, "not a JSON object", fix)
    if not isinstance(doc.get("held"), bool) or not isinstance(doc.get("held_under_gravity"), bool):
        raise InputError.at(path, "held", "missing verdict", fix)
    name = plan_override if plan_override is not None else doc.get("plan")
    if not isinstance(name, (str, Path)):
        raise InputError.at(path, "plan", "the report names no plan", "pass --plan PLAN")
    plan_path = next((p for p in (Path(name), path.parent / Path(name).name) if p.is_file()), None)
    if plan_path is None:
        raise InputError.at(path, "plan", f"plan {name} not found", "pass --plan PLAN")
    plan = parse_plan(plan_path, read_bytes(plan_path))
    mot = sub(doc, "motors")
    release = mot.get("at_release")
    at_release = numbers(path, "motors.at_release", release, (len(plan.motors),)) if release is not None else None
    trace = doc.get("object_path")
    pts = numbers(path, "object_path.position", trace.get("position"), (-1, 3)) if isinstance(trace, dict) else None
    return ShowSim(str(path), doc, plan, doc["held"], doc["held_under_gravity"], at_release, pts)
