"""HSP/1 driver: frame codec, plan input, stream building, the `send` session and the emulated HERI II.

Independent of the planner: plans are read and validated here from their JSON form.
"""
