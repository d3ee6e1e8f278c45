"""`eegrasp show`: scenes of hands, plans, search results and simulation reports as HTML and PNG.

`documents` reads the inputs, `build` turns them into a `scene.Scene` (drawing only what the
documents hold, the hand placed by its own kinematics), `html` and `png` draw a scene.
"""
