"""Primitive grasping actions (ROSEE): extraction, the primitive matrix P, JSON and ROSEE YAML I/O."""

from eegrasp.primitives.extract import ExtractSettings, extract_primitives
from eegrasp.primitives.io import dumps_set, load_primitives
from eegrasp.primitives.model import Primitive, PrimitiveSet, State

__all__ = [
    "ExtractSettings",
    "Primitive",
    "PrimitiveSet",
    "State",
    "dumps_set",
    "extract_primitives",
    "load_primitives",
]
