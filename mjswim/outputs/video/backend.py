"""The off-screen OpenGL backend: which one this process uses, and a renderer on it.

The backend is picked once per process (:func:`gl_backend`): ``$MUJOCO_GL`` if the user set
it, else EGL, else OSMesa, each probed in a subprocess because PyOpenGL fixes its platform at
first import and cannot switch afterwards.  ``mujoco.Renderer`` uses the backend that
``import mujoco`` chose from ``$MUJOCO_GL``, so :func:`gl_backend` sets it before mujoco is
first imported (``mjswim render`` does); if mujoco was imported with another backend,
:func:`renderer` says so instead of failing inside OpenGL.  mujoco is imported inside the
functions for that reason.
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys

from ...errors import RenderUnavailable

GL_BACKENDS = ("egl", "osmesa")
INSTALL_HINT = ("install an off-screen OpenGL: EGL (Debian/Ubuntu: apt-get install libegl1 "
                "libgl1-mesa-dri) or OSMesa (apt-get install libosmesa6), or set MUJOCO_GL to a "
                "backend that works here")

_PROBE = """
import mujoco, sys
backend = sys.argv[1]
if backend == "egl":
    from mujoco.egl import GLContext
elif backend == "osmesa":
    from mujoco.osmesa import GLContext
else:
    from mujoco.glfw import GLContext
ctx = GLContext(16, 16)
ctx.make_current()
m = mujoco.MjModel.from_xml_string("<mujoco/>")
con = mujoco.MjrContext(m, mujoco.mjtFontScale.mjFONTSCALE_100)
con.free()
ctx.free()
"""


def _probe(backend: str) -> str | None:
    """None if ``backend`` makes a GL context in a fresh interpreter, else the error's last line."""
    env = dict(os.environ, MUJOCO_GL=backend)
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        proc = subprocess.run([sys.executable, "-c", _PROBE, backend], env=env, capture_output=True,
                              text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as err:
        return str(err)
    if proc.returncode == 0:
        return None
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    return lines[-1] if lines else f"exit status {proc.returncode}"


def install_hint(backend: str | None = None) -> str:
    """What to install for ``backend`` (None: any off-screen backend)."""
    if backend == "egl":
        return "install EGL (Debian/Ubuntu: apt-get install libegl1 libgl1-mesa-dri)"
    if backend == "osmesa":
        return "install OSMesa (Debian/Ubuntu: apt-get install libosmesa6)"
    return INSTALL_HINT


@functools.lru_cache(maxsize=1)
def gl_backend() -> str:
    """The off-screen OpenGL backend of this process: ``$MUJOCO_GL``, else egl, else osmesa.

    Each candidate is probed in a subprocess (``import mujoco`` itself fails when MUJOCO_GL names
    a backend whose library is missing).  Sets ``MUJOCO_GL`` (if unset) so that a later
    ``import mujoco`` agrees.  Raises :class:`RenderUnavailable` naming what to install.
    """
    user = os.environ.get("MUJOCO_GL", "").strip().lower()
    if user:
        err = _probe(user)
        if err is not None:
            raise RenderUnavailable(f"MUJOCO_GL={user} cannot make an OpenGL context here ({err}): "
                                    f"{install_hint(user)}, or unset MUJOCO_GL to try egl, then osmesa")
        return user
    errors = []
    for backend in GL_BACKENDS:
        err = _probe(backend)
        if err is None:
            os.environ["MUJOCO_GL"] = backend
            return backend
        errors.append(f"{backend}: {err}")
    raise RenderUnavailable("no off-screen OpenGL context could be made (" + "; ".join(errors)
                            + "): " + INSTALL_HINT)


def _font_scale(height: int):
    import mujoco

    fs = mujoco.mjtFontScale
    if height < 300:
        return fs.mjFONTSCALE_50
    if height < 700:
        return fs.mjFONTSCALE_100
    if height < 1100:
        return fs.mjFONTSCALE_150
    return fs.mjFONTSCALE_200


def renderer(model, width: int, height: int, maxgeom: int):
    """A ``mujoco.Renderer`` for ``model`` at ``width`` x ``height`` with room for ``maxgeom``
    geoms, or RenderUnavailable.

    The off-screen buffer is sized by ``<visual><global offwidth offheight>``, a visual-only
    setting, raised here when the requested frame is larger.  MuJoCo picks its OpenGL backend
    when it is first imported (from ``$MUJOCO_GL``): :func:`gl_backend` must run before that.
    """
    backend = gl_backend()
    import mujoco
    from mujoco.rendering.classic import gl_context

    chosen = getattr(gl_context, "_MUJOCO_GL", backend) or "glfw"
    if chosen != backend:
        raise RenderUnavailable(
            f"mujoco was imported with MUJOCO_GL={chosen!r} before an off-screen backend was "
            f"chosen; set MUJOCO_GL={backend} in the environment before importing mujoco "
            "(mjswim render does this itself)")
    model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
    model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
    try:
        r = mujoco.Renderer(model, height=height, width=width, max_geom=maxgeom,
                            font_scale=_font_scale(height))
    except Exception as err:  # the GL backends raise assorted errors on failure
        raise RenderUnavailable(f"making a {backend} OpenGL context failed ({err}); "
                                f"{INSTALL_HINT}") from err
    # No shadow map (4096^2 by default): it is most of the cost of a frame under software
    # rendering, and a swimmer in a fluid has nothing to cast a shadow on.
    r.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
    return r


__all__ = ["GL_BACKENDS", "INSTALL_HINT", "gl_backend", "install_hint", "renderer"]
