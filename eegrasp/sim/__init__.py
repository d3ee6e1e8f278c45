"""Physics validation of plans in MuJoCo: model generation, the grasp scenario and its report.

`mujoco` is an optional dependency (the `sim` extra); only `scenario` and the compile helpers
import it, inside their functions, so the MJCF builder itself works without it.
"""
