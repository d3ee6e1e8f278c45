"""The hand model: one validated `Hand` from YAML profiles, URDF+SRDF or xacro, with batched
kinematics, couplings and collision geometry."""

from eegrasp.hand.loader import load_hand
from eegrasp.hand.model import Finger, Hand, HandData, Joint, Mimic, Shape

__all__ = ["Finger", "Hand", "HandData", "Joint", "Mimic", "Shape", "load_hand"]
