"""The MuJoCo route's machinery: the engine plugins (plugin, C source in native/), the models
built from mjcf/ (multibody: the paper's swimmers; bead_multibody: swimmer files) and the one
stepping loop (runner).  mjswim.simulate runs and extrapolates them.
"""

# mujoco first: importing it runs its plugin entry points, mjswim's among them
# (plugin.load_if_built); were plugin.py the module being imported, that would find it half made.
import mujoco  # noqa: E402,F401
