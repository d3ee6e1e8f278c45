"""Extracted primitives cached by the hand's content: `plan` and `search` skip the extraction (~0.25 s).

The key is a SHA-256 over the eegrasp version, the extraction settings, the bytes of every file the
hand was read from (profile, URDF, SRDF, xacro, meshes) and a digest of the loaded kinematics and
collision geometry (so the same file read with other options is another entry). Entries live in the
user's cache folder (`$XDG_CACHE_HOME/eegrasp/primitives`, default `~/.cache/...`) as the
`eegrasp-primitives/1` JSON `eegrasp extract` writes, written atomically; an entry that does not
parse or validate against the hand is ignored and rebuilt, and an unwritable cache folder only costs
the time (the cache is an optimisation, never a source of errors). `EEGRASP_NO_CACHE=1` turns it off.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

from eegrasp import __version__

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand
    from eegrasp.primitives.extract import ExtractSettings
    from eegrasp.primitives.model import PrimitiveSet


def cache_dir() -> Path:
    """The primitives cache folder, in eegrasp's cache folder (XDG base directory rules)."""
    from eegrasp.arraycache import cache_root  # lazy: it imports numpy

    return cache_root() / "primitives"


def hand_key(hand: Hand, settings: ExtractSettings | None = None) -> str:
    """The content hash that names a hand's cache entry."""
    import numpy as np

    h = hashlib.sha256()
    h.update(f"eegrasp {__version__}\n{settings!r}\n".encode())
    files = list(hand.sources)
    files += [s.source for shapes in hand.collision.values() for s in shapes if s.source]
    for f in files:
        try:
            h.update(Path(f).read_bytes())
        except OSError:
            h.update(f"missing {f}".encode())
    for j in hand.joints:
        mimic = None if j.mimic is None else (j.mimic.joint, j.mimic.multiplier, j.mimic.offset,
                                              None if j.mimic.expression is None else j.mimic.expression.text)
        h.update(repr((j.name, j.type, j.parent, j.child, j.lower, j.upper, mimic, j.passive, j.rest)).encode())
        h.update(np.asarray(j.origin, float).tobytes() + np.asarray(j.axis, float).tobytes())
    for link, shapes in sorted(hand.collision.items()):
        for s in shapes:
            h.update(repr((link, s.kind, tuple(s.size))).encode() + np.asarray(s.origin, float).tobytes())
            if s.vertices is not None:
                h.update(np.asarray(s.vertices, float).tobytes())
    h.update(repr((hand.actuators, [(f.name, f.tip, f.actuator_ids) for f in hand.fingers])).encode())
    return h.hexdigest()


def cached_primitives(hand: Hand) -> PrimitiveSet:
    """The hand's extracted primitives: from the cache, else extracted and stored."""
    from eegrasp.errors import InputError
    from eegrasp.primitives.extract import ExtractSettings, extract_primitives
    from eegrasp.primitives.io import dumps_set, from_document

    settings = ExtractSettings()
    if os.environ.get("EEGRASP_NO_CACHE"):
        return extract_primitives(hand, settings)
    path = cache_dir() / f"{hand_key(hand, settings)}.json"
    try:
        return from_document(json.loads(path.read_text(encoding="utf-8")), hand, str(path))
    except (OSError, ValueError, InputError):  # absent, unreadable or corrupt: rebuild it
        pass
    pset = extract_primitives(hand, settings)
    try:
        from eegrasp.jsonio import write_atomic

        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, dumps_set(pset))
    except OSError:
        pass
    return pset


def hand_primitives(hand: Hand, path: str | os.PathLike[str] | None) -> tuple[PrimitiveSet, str]:
    """The primitives `plan`, `search` and dataset jobs use: read from `path` (eegrasp JSON or a ROSEE
    folder), else extracted from the hand through this cache; and the source their errors name."""
    if path is not None:
        from eegrasp.primitives.io import load_primitives

        return load_primitives(path, hand), str(path)
    return cached_primitives(hand), "extracted primitives"
