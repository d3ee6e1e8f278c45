"""Objects: the superquadric model (inside-outside, radial distance, normals, surface) and object YAML."""

from eegrasp.objects.io import ObjectSpec, Pose, load_object, parse_pose
from eegrasp.objects.superquadric import Superquadric, spow

__all__ = ["ObjectSpec", "Pose", "Superquadric", "load_object", "parse_pose", "spow"]
