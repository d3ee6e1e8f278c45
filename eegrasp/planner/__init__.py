"""The two-phase planner: workspaces, contact regions, closure, selection, forces, motors, decomposition."""
