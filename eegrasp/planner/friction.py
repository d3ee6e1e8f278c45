"""The object's own friction: an object file's `friction:` (pad–object μ) overrides the profile's.

Friction is a property of the pair of surfaces; the profile's finger μ is the value for an unknown
object. When the object file states its μ, every finger uses it for that object, in `plan` and
`search` alike; the plan's contacts record the μ used (docs/objects.md).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from eegrasp.hand.model import Hand


def with_object_friction(hand: Hand, friction: float | None) -> Hand:
    """The hand with every finger's μ set to the object's (the hand itself when the object gives none)."""
    if friction is None:
        return hand
    fingers = tuple(dataclasses.replace(f, friction=float(friction)) for f in hand.fingers)
    return dataclasses.replace(hand, fingers=fingers)
