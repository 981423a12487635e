"""The MuJoCo route's machinery: the engine plugins (plugin, C source in native/), the one
builder of every swimmer's model from the frame in mjcf/ (builder), the compiled swimmer and
what reads, drives and checks it (swimmer), and the one stepping loop (runner).
mjswim.simulate runs and extrapolates them.
"""

# mujoco first: importing it runs its plugin entry points, mjswim's among them
# (plugin.load_if_built); were plugin.py the module being imported, that would find it half made.
import mujoco  # noqa: E402,F401
