"""eegrasp: a generic grasp planner built on end-effector-specific primitive grasping actions."""

__version__ = "0.1.0"
