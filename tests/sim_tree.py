"""A hand-built kinematic tree with the `Hand` attributes the MJCF builder reads.

It lets the simulator tests run on an analytic two-finger parallel gripper whose every number is
known by hand, independently of the hand readers.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _T(xyz: tuple[float, float, float]) -> np.ndarray:
    """Pure translation as a 4×4 transform."""
    T = np.eye(4)
    T[:3, 3] = xyz
    return T


@dataclass(frozen=True)
class Mimic:
    joint: str
    multiplier: float = 1.0
    offset: float = 0.0
    expression: str | None = None


@dataclass(frozen=True)
class Joint:
    name: str
    type: str
    parent: str
    child: str
    origin: np.ndarray
    axis: np.ndarray
    lower: float
    upper: float
    mimic: Mimic | None = None
    passive: bool = False
    rest: float = 0.0


@dataclass(frozen=True)
class Shape:
    kind: str
    origin: np.ndarray
    size: tuple[float, ...] = ()
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True)
class Finger:
    name: str
    links: tuple[str, ...]
    tip: str
    friction: float = 0.5
    torsion_friction: float = 0.0


@dataclass(frozen=True)
class HandData:
    stiffness: np.ndarray | None = None
    torque_limit: np.ndarray | None = None


@dataclass
class TreeHand:
    """Parallel gripper: palm box, two box fingers on prismatic joints; the right mimics the left."""

    name: str = "gripper"
    root: str = "palm"
    stiffness: float = 400.0  # N/m
    joints: tuple[Joint, ...] = field(init=False)

    def __post_init__(self) -> None:
        self.links = ("palm", "left_finger", "right_finger")
        self.joints = (
            Joint(
                "left",
                "prismatic",
                "palm",
                "left_finger",
                _T((0, 0.05, 0.05)),
                np.array([0.0, -1.0, 0.0]),
                0.0,
                0.04,
            ),
            Joint(
                "right",
                "prismatic",
                "palm",
                "right_finger",
                _T((0, -0.05, 0.05)),
                np.array([0.0, 1.0, 0.0]),
                0.0,
                0.04,
                mimic=Mimic("left"),
            ),
        )
        self.joint_index = {j.name: i for i, j in enumerate(self.joints)}
        self.actuators = ("left",)
        self.actuator_index = {"left": 0}
        self.n_actuators = 1
        self.actuator_lower = np.array([0.0])
        self.actuator_upper = np.array([0.04])
        finger_box = (Shape("box", np.eye(4), (0.02, 0.01, 0.08)),)
        self.collision = {
            "palm": (Shape("box", np.eye(4), (0.08, 0.12, 0.02)),),
            "left_finger": finger_box,
            "right_finger": finger_box,
        }
        self.fingers = (
            Finger("left", ("palm", "left_finger"), "left_finger"),
            Finger("right", ("palm", "right_finger"), "right_finger"),
        )
        self.data = HandData(stiffness=np.array([self.stiffness]), torque_limit=np.array([50.0]))

    def mimic_root(self, name: str) -> str | None:
        """Actuated joint at the root of a mimic chain."""
        j = self.joints[self.joint_index[name]]
        while j.mimic is not None:
            j = self.joints[self.joint_index[j.mimic.joint]]
        return j.name if j.name in self.actuator_index else None

    def joint_positions(self, qa: np.ndarray) -> np.ndarray:
        """Both fingers move by the actuator value (the mimic has multiplier 1)."""
        qa = np.atleast_2d(qa)
        return np.concatenate([qa[:, :1], qa[:, :1]], axis=1)
