"""The two-phase grasp planner: workspaces, contact regions, force closure, forces, motors, primitives."""
