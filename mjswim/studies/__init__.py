"""Studies built on the routes: optimal frequencies (optimize) and forcings (actuation),
stability in eps (stability), parameter sweeps (sweep), and the cross-check of the three
routes (crosscheck).
"""
