"""eegrasp's primitives JSON document (format `eegrasp-primitives/1`) and `load_primitives`.

The JSON is the default output of `eegrasp extract`; its layout is documented in docs/extract.md.
`load_primitives` reads it, or a ROSEE folder, and validates every actuator and finger name
against the hand, so a planner never combines primitives of another hand.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from eegrasp import validate
from eegrasp.errors import InputError
from eegrasp.primitives.model import (
    PRIMITIVE_TYPES,
    Primitive,
    PrimitiveSet,
    State,
    base_type,
    make_id,
    make_primitive,
    sort_key,
    type_number,
)

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.jsonio import JsonObject
    from eegrasp.validate import Raw

FORMAT = "eegrasp-primitives/1"


def _clean(x: float) -> float:
    """-0.0 → 0.0 so output bytes do not depend on the sign of zero."""
    x = float(x)
    return 0.0 if x == 0.0 else x


def to_document(pset: PrimitiveSet) -> JsonObject:
    """The JSON document of a PrimitiveSet (deterministic key order)."""
    prims = []
    for p in pset.available:
        states = []
        for st in p.states:
            d: JsonObject = {"positions": {a: _clean(v) for a, v in zip(pset.actuators, st.positions,
                                                                          strict=True)}}
            if st.label:
                d["label"] = st.label
            if st.optional:
                d["optional"] = st.optional
            states.append(d)
        prims.append({
            "id": p.id,
            "type": p.type,
            "primitive_type": p.type_number,
            "key": p.key if isinstance(p.key, str) else list(p.key),
            "fingers": list(p.fingers),
            "joints_involved": list(p.joints_involved),
            "vector": [_clean(v) for v in p.vector],
            "states": states,
        })
    return {
        "format": FORMAT,
        "hand": pset.meta.get("hand"),
        "actuators": list(pset.actuators),
        "fingers": list(pset.fingers),
        "run": pset.meta,
        "empty_types": list(pset.empty_types),
        "primitives": prims,
    }


def dumps_set(pset: PrimitiveSet) -> str:
    """The JSON text (with a final newline)."""
    from eegrasp.jsonio import dumps

    return dumps(to_document(pset)) + "\n"


def _err(src: str, place: str, problem: str, fix: str = "regenerate it with eegrasp extract") -> InputError:
    return InputError.at(src, place, problem, fix)


def from_document(doc: Raw, hand: Hand, src: str = "<json>") -> PrimitiveSet:
    """Validate a primitives JSON document against `hand` and rebuild it in hand actuator order."""
    if not isinstance(doc, Mapping) or doc.get("format") != FORMAT:
        raise _err(src, "format", f"not an {FORMAT} document")
    acts = doc.get("actuators")
    if not isinstance(acts, list) or not all(isinstance(a, str) for a in acts):
        raise _err(src, "actuators", "missing or not a list of names")
    hand_acts = tuple(hand.actuators)
    unknown = [a for a in acts if a not in hand_acts]
    if unknown:
        raise _err(src, "actuators", f"{unknown[0]!r} is not an actuator of hand {hand.name}",
                   f"use primitives extracted for this hand (actuators: {', '.join(hand_acts)})")
    missing = [a for a in hand_acts if a not in acts]
    if missing:
        raise _err(src, "actuators", f"actuator {missing[0]!r} of hand {hand.name} is missing",
                   "re-run eegrasp extract on this hand")
    finger_names = {f.name for f in hand.fingers}
    prims_in = doc.get("primitives")
    if not isinstance(prims_in, list):
        raise _err(src, "primitives", "missing or not a list")
    out: list[Primitive] = []
    for k, d in enumerate(prims_in):
        place = f"primitives[{k}]"
        if not isinstance(d, Mapping):
            raise _err(src, place, "not an object")
        action = d.get("type")
        if not isinstance(action, str) or base_type(action) not in PRIMITIVE_TYPES:
            raise _err(src, f"{place}.type", f"unknown primitive type {action!r}",
                       "use one of " + ", ".join(PRIMITIVE_TYPES))
        fingers = d.get("fingers")
        if not isinstance(fingers, list) or not fingers or not all(isinstance(f, str) for f in fingers):
            raise _err(src, f"{place}.fingers", "missing or not a list of names")
        bad = [f for f in fingers if f not in finger_names]
        if bad:
            raise _err(src, f"{place}.fingers", f"{bad[0]!r} is not a finger of hand {hand.name}",
                       f"use primitives of this hand (fingers: {', '.join(sorted(finger_names))})")
        involved = d.get("joints_involved", [])
        if not isinstance(involved, list) or any(j not in hand_acts for j in involved):
            raise _err(src, f"{place}.joints_involved", "not a list of this hand's actuators")
        states_in = d.get("states")
        if not isinstance(states_in, list) or not states_in:
            raise _err(src, f"{place}.states", "missing or empty")
        states = []
        for s_i, st in enumerate(states_in):
            sp = f"{place}.states[{s_i}]"
            pos = st.get("positions") if isinstance(st, Mapping) else None
            if not isinstance(pos, Mapping) or set(pos) != set(hand_acts):
                raise _err(src, f"{sp}.positions", "must map every actuator of the hand to a number")
            vals = [validate.number(src, f"{sp}.positions.{a}", pos[a], fix="regenerate it with eegrasp extract")
                    for a in hand_acts]
            opt = st.get("optional", {})
            if not isinstance(opt, Mapping):
                raise _err(src, f"{sp}.optional", "not an object")
            states.append(State(np.array(vals), optional=dict(opt), label=st.get("label")))
        key_in = d.get("key")
        key: str | tuple[str, ...]
        if base_type(action) == "singleJointMultipleTips":
            if key_in not in hand_acts:
                raise _err(src, f"{place}.key", "SJMT key must be an actuator of the hand")
            key = str(key_in)
        else:
            key = tuple(sorted(fingers))
        p = make_primitive(action, key, fingers, tuple(a for a in hand_acts if a in involved), states)
        if "id" in d and d["id"] != make_id(action, key):
            raise _err(src, f"{place}.id", f"{d['id']!r} does not match type and key ({p.id})")
        if "primitive_type" in d and d["primitive_type"] != type_number(action):
            raise _err(src, f"{place}.primitive_type", f"{d['primitive_type']!r} does not match {action}")
        out.append(p)
    out.sort(key=sort_key)
    run = doc.get("run")
    empty = doc.get("empty_types")
    return PrimitiveSet(actuators=hand_acts, available=tuple(out), fingers=tuple(f.name for f in hand.fingers),
                        meta=dict(run) if isinstance(run, Mapping) else {},
                        empty_types=tuple(empty) if isinstance(empty, list) else ())


def _check_limits(pset: PrimitiveSet, hand: Hand, src: str) -> PrimitiveSet:
    """Refuse a primitive whose stored configuration leaves the hand's actuator limits (an edited or
    foreign file): the decomposition would command motors where they cannot go."""
    lo, hi = np.asarray(hand.actuator_lower, float), np.asarray(hand.actuator_upper, float)
    tol = 1e-6 * np.maximum(1.0, hi - lo)  # files round what extract wrote exactly
    for p in pset.available:
        for st in p.states:
            out = (st.positions < lo - tol) | (st.positions > hi + tol)
            if out.any():
                i = int(np.argmax(out))
                raise _err(src, f"{p.id}.{hand.actuators[i]}", f"position {st.positions[i]:g} is outside the "
                           f"actuator's limits [{lo[i]:g}, {hi[i]:g}]", "re-run eegrasp extract on this hand")
    return pset


def load_primitives(path: str | os.PathLike[str], hand: Hand) -> PrimitiveSet:
    """Read primitives for `hand` from our JSON file or a ROSEE folder (validated, hand order, within the
    actuator limits)."""
    from eegrasp.hand.files import read_text
    from eegrasp.primitives.rosee import read_rosee_dir
    from eegrasp.textfile import parse_json

    p = Path(path)
    if p.is_dir():
        prims = read_rosee_dir(p, tuple(hand.actuators), [f.name for f in hand.fingers])
        run_file = p / "eegrasp-run.json"
        meta: JsonObject = {"source": "rosee"}
        if run_file.is_file():
            record = parse_json(read_text(run_file, "run record"), run_file, "regenerate it with eegrasp extract")
            if not isinstance(record, dict):
                raise InputError.at(run_file, None, "malformed JSON: not an object",
                                    "regenerate it with eegrasp extract")
            meta = dict(record)
        return _check_limits(PrimitiveSet(actuators=tuple(hand.actuators), available=tuple(prims),
                                          fingers=tuple(f.name for f in hand.fingers), meta=meta), hand, str(p))
    text = read_text(p, "primitives file")
    doc = parse_json(text, p, "regenerate it with eegrasp extract")
    return _check_limits(from_document(doc, hand, str(p)), hand, str(p))
