"""The MuJoCo route's machinery: the engine plugins (plugin, C source in native/), the models
built from mjcf/ (multibody: the paper's swimmers; bead_multibody: swimmer files) and the one
stepping loop (runner).  mjswim.simulate runs and extrapolates them.
"""
