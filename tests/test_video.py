"""Off-screen videos: a short clip rendered, written, decoded and checked; drawing helpers;
the one view of every swimmer (camera, text, panel).

The clips are tiny (96x72, a handful of frames) so that they run in the default test run; the
``render`` marker only labels them (``-m "not render"`` leaves them out on a machine without
an off-screen OpenGL).  Swimmers come from the shipped swimmer files (``table1`` is the paper's
Table 1 swimmer, on the line layout; ``triangle`` a planar one, on the space layout).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from mjswim.outputs import video
from mjswim.params import ParameterError

SCRIPT = shutil.which("mjswim") or str(Path(sys.executable).with_name("mjswim"))


def _model(name, eps=None, **overrides):
    """(Swimmer, orbit, settings) of a shipped swimmer file, as ``mjswim render`` makes them."""
    from mjswim.simulate import swimmer_model
    from mjswim.swimmers import load_swimmer

    return swimmer_model(load_swimmer(name), eps, **overrides)


@pytest.fixture(scope="module")
def two_muscle():
    """Table 1 at eps = 0.7: the swimmer and the overdamped orbit it starts on."""
    return _model("table1", 0.7)


def _orange_column(img):
    """Mean column of the spheres' (orange) pixels: where the swimmer is in the frame."""
    r, g, b = (img[..., k].astype(float) for k in range(3))
    mask = (r > 90) & (r > 1.25 * g) & (g > 1.3 * b)
    assert mask.sum() > 20, "no sphere pixels found"
    return float(np.nonzero(mask)[1].mean())


@pytest.mark.render
@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_short_clip_decodes_with_count_size_content_and_motion(two_muscle, tmp_path, suffix):
    sw, orbit, _ = two_muscle
    periods, fpp = 10, 1
    settings = video.VideoSettings(width=96, height=72, fps=10, frames_per_period=fpp,
                                   follow=False, text=False)
    info = video.render_to_file(sw, periods, tmp_path / f"clip{suffix}", orbit=orbit,
                                settings=settings)
    clip = video.decode(info.path)
    assert info.frames == periods * fpp + 1
    assert clip.shape == (periods * fpp + 1, 72, 96, 3)
    # Not blank: every frame has structure (spheres on a dark background).
    assert np.all(clip.reshape(len(clip), -1).std(axis=1) > 10)
    # The swimmer moved: with the camera fixed on the start, the spheres' pixels shift by the
    # net displacement (Table 1 swims towards +x, about 0.005 body lengths a period).
    assert info.delta_x_total > 0.02
    shift = _orange_column(clip[-1]) - _orange_column(clip[0])
    px_per_length = 96 / (2 * 1.45 * np.tan(np.radians(22.5)) * 96 / 72)
    assert shift == pytest.approx(info.delta_x_total * px_per_length, rel=0.5)
    assert shift > 1.0


@pytest.mark.render
def test_frames_follow_the_centroid_with_overlay_and_panel(two_muscle):
    sw, orbit, _ = two_muscle
    settings = video.VideoSettings(width=256, height=192, frames_per_period=4, panel=True)
    clip = video.render(sw, 1, orbit=orbit, settings=settings)
    assert clip.shape == (5, 192, 256 + 192, 3) and clip.dtype == np.uint8
    assert settings.frame_size == (448, 192)
    # Following camera: the spheres stay put in the frame (same shape after one period).
    assert abs(_orange_column(clip[-1, 40:, :256]) - _orange_column(clip[0, 40:, :256])) < 1.0
    # The text changes with time (top-left corner), and the panel is mostly light background.
    assert np.any(clip[0, :30, :60] != clip[-1, :30, :60])
    assert clip[:, :, 256:].mean() > 150
    # The panel traces the loop: more green pixels at the end than at the start.
    green = (clip[:, :, 256:, 1] > 100) & (clip[:, :, 256:, 0] < 80)
    assert green[-1].sum() > green[0].sum() + 50


@pytest.mark.render
def test_prescribed_png_through_the_cli(tmp_path):
    out = tmp_path / "frame.png"
    r = subprocess.run([SCRIPT, "render", "--variant", "prescribed", "--periods", "1",
                        "--frames-per-period", "2", "--width", "96", "--height", "72",
                        "--out", str(out), "--json"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["frames"] == 1 and d["width"] == 96 and d["height"] == 72
    assert d["variant"] == "prescribed" and d["gl_backend"] in ("egl", "osmesa", "glfw", "glx")
    from PIL import Image

    with Image.open(out) as im:
        assert im.size == (96, 72)


def _run_states(sw, orbit, periods=1, samples=8):
    """qpos and act at ``samples`` times a period of a run of ``sw`` from the orbit."""
    import mujoco

    from mjswim.engine import runner
    from mjswim.engine.swimmer import start_state

    data = mujoco.MjData(sw.model)
    start_state(sw, data, orbit, "orbit")
    rec = runner.Recorder()
    runner.run(sw, data, runner.chunks(sw.steps_per_period, samples, periods), [rec])
    return np.hstack([rec.qpos, rec.act])


def _same_picture(model, name, eps):
    """The pure-Python force path steps the same swimmer as the engine plugin: the two runs agree
    to round-off, so a video of either is the same video, byte for byte.

    Measured: over a period the states differ by 1e-16 (Table 1) and 1.2e-12 (triangle) body
    lengths; the renderer takes positions in float32 (a relative 6e-8), so a difference of 1e-12
    moves no vertex by a representable step and every pixel must agree.  An 8/255 tolerance per
    pixel would have passed two different motions."""
    sw, orbit, _ = model
    python_sw, _, _ = _model(name, eps, orbit=orbit, force_path="python")
    assert sw.force_path == "plugin" and python_sw.force_path == "python"
    fast, slow = _run_states(sw, orbit), _run_states(python_sw, orbit)
    assert np.abs(fast - slow).max() < 1e-10
    settings = video.VideoSettings(width=96, height=72, frames_per_period=4, text=False)
    a = video.render(sw, 0.5, orbit=orbit, settings=settings)
    b = video.render(python_sw, 0.5, orbit=orbit, settings=settings)
    assert a.shape == b.shape == (3, 72, 96, 3)
    assert np.array_equal(a, b)


@pytest.mark.render
def test_python_force_renders_the_same_picture(two_muscle):
    _same_picture(two_muscle, "table1", 0.7)


def test_cli_errors_name_the_fix(tmp_path):
    r = subprocess.run([SCRIPT, "render", "--periods", "1", "--out", str(tmp_path / "x.mp4")],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "--eps is required" in r.stderr
    r = subprocess.run([SCRIPT, "render", "--eps", "0.7", "--width", "95", "--out",
                        str(tmp_path / "x.mp4")], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "even number of pixels" in r.stderr


@pytest.mark.parametrize("user, probes, message", [
    # MUJOCO_GL names a backend whose library is missing: name the package for that backend.
    ("osmesa", {"osmesa": "OSError: libOSMesa.so: cannot open shared object file"},
     r"MUJOCO_GL=osmesa cannot make an OpenGL context here \(OSError: libOSMesa.so: cannot open "
     r"shared object file\): install OSMesa \(Debian/Ubuntu: apt-get install libosmesa6\), or "
     r"unset MUJOCO_GL"),
    ("egl", {"egl": "RuntimeError: no EGL display"}, r"apt-get install libegl1 libgl1-mesa-dri"),
    # Nothing set and neither backend works: both reasons, and what to install.
    ("", {"egl": "no EGL display", "osmesa": "no libOSMesa"},
     r"no off-screen OpenGL context could be made \(egl: no EGL display; osmesa: no libOSMesa\): "
     r"install an off-screen OpenGL"),
])
def test_unusable_backend_says_what_to_install(monkeypatch, user, probes, message):
    """Whatever this machine has: the probes are made to fail, so the error path always runs."""
    monkeypatch.setattr(video.backend, "_probe", lambda backend: probes.get(backend, "unexpected probe"))
    monkeypatch.setenv("MUJOCO_GL", user)
    video.gl_backend.cache_clear()
    try:
        with pytest.raises(video.RenderUnavailable, match=message):
            video.gl_backend()
    finally:
        video.gl_backend.cache_clear()


def test_a_working_backend_is_kept_and_exported(monkeypatch):
    monkeypatch.setattr(video.backend, "_probe", lambda backend: None if backend == "osmesa" else "no EGL")
    monkeypatch.setenv("MUJOCO_GL", "")      # unset for gl_backend; restored afterwards
    video.gl_backend.cache_clear()
    try:
        assert video.gl_backend() == "osmesa"
        assert os.environ["MUJOCO_GL"] == "osmesa"      # so that `import mujoco` agrees
    finally:
        video.gl_backend.cache_clear()


def test_render_with_an_unusable_backend_is_one_line(tmp_path):
    r = subprocess.run([SCRIPT, "render", "--eps", "0.7", "--out", str(tmp_path / "x.mp4")],
                       capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MUJOCO_GL="nosuch"))
    assert r.returncode == 2 and len(r.stderr.splitlines()) == 1
    assert "MUJOCO_GL=nosuch cannot make an OpenGL context here" in r.stderr
    assert "unset MUJOCO_GL" in r.stderr and list(tmp_path.iterdir()) == []


def test_settings_validation_and_duration():
    with pytest.raises(ParameterError, match="even"):
        video.VideoSettings(width=97)
    with pytest.raises(ParameterError, match="frames_per_period"):
        video.VideoSettings(frames_per_period=0)
    assert video.VideoSettings.frames_per_period_for(4.0, periods=10, fps=30) == 12
    assert video.VideoSettings(frames_per_period=12).seconds(10) == pytest.approx(121 / 30)
    assert video.VideoSettings(frames_per_period=8).frame_count(20.25) == 163
    with pytest.raises(ParameterError, match="write .mp4 or .gif"):
        video.write([], "x.avi", 30)
    # The render command's default number of periods is the settings' own.
    assert video.VideoSettings().periods == 6
    with pytest.raises(ParameterError, match="periods"):
        video.VideoSettings(periods=0)


def test_importing_the_video_package_leaves_mujoco_unimported():
    """The command line chooses the GL backend (MUJOCO_GL) after importing the package: mujoco
    must not have been imported by then."""
    code = ("import sys; from mjswim.outputs import video; video.VideoSettings(); "
            "print('mujoco' in sys.modules)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "False"


def test_the_panel_draws_the_reference_loop_over_the_trace():
    """The traced loop (thick, green) lies on the reference loop it follows: the reference must
    still show, a dark line over it, not hide under it."""
    t = np.linspace(0.0, 2 * np.pi, 201)
    loop = np.stack([0.5 + 0.1 * np.cos(t), 0.5 + 0.05 * np.sin(t)])
    panel = video.ShapePanel(240, loop, "orbit")
    before = panel.image()
    panel.extend(loop.T)                  # MuJoCo traced exactly the reference
    after = panel.image()
    xy = np.rint(panel.pixels(loop.T[5:-5:10])).astype(int)   # away from the current point
    # Along the loop, within a pixel of it: the reference's dark grey over the trace's green.
    dark = after.max(axis=-1) < 70
    near = [dark[r - 1:r + 2, c - 1:c + 2].any() for c, r in xy]
    assert all(near), near
    def green(img):
        return ((img[..., 1] > 100) & (img[..., 0] < 80) & (img[..., 2] < 100)).sum()

    assert green(after) > green(before) + 300     # the trace shows either side of the reference


def test_tension_colour_is_grey_when_slack_red_pulling_blue_pushing():
    grey, red, blue = (video.tension_colour(t, 1.0) for t in (0.0, 2.0, -2.0))
    assert grey[0] == grey[1] == grey[2]
    assert red[0] > 0.8 and red[2] < 0.2 and blue[2] > 0.8 and blue[0] < 0.2
    half = video.tension_colour(0.5, 1.0)
    assert grey[0] < half[0] < red[0]


def test_draw_polyline_marks_the_segment_only():
    img = np.zeros((20, 30, 3), np.uint8)
    video.draw_polyline(img, np.array([[2.0, 10.0], [27.0, 10.0]]), (255, 0, 0), 1.0)
    rows = np.nonzero(img[..., 0].any(axis=1))[0]
    cols = np.nonzero(img[..., 0].any(axis=0))[0]
    assert rows.min() >= 9 and rows.max() <= 11
    assert cols.min() == 1 and cols.max() == 28
    assert not img[..., 1:].any()


# -- bead swimmers (swimmer files) ------------------------------------------------------------------

def _camera_axes_of_mujoco(azimuth, elevation):
    """(forward, up) of MuJoCo's own free camera at these angles (mjv_updateScene, no GL)."""
    import mujoco

    m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size="0.1"/></worldbody></mujoco>')
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    scene, cam = mujoco.MjvScene(m, 10), mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation, cam.distance = azimuth, elevation, 2.0
    mujoco.mjv_updateScene(m, d, mujoco.MjvOption(), None, cam, mujoco.mjtCatBit.mjCAT_ALL, scene)
    return np.array(scene.camera[0].forward), np.array(scene.camera[0].up)


@pytest.mark.parametrize("azimuth, elevation", [(90, 0), (30, -20), (123, -90), (10, 90), (-45, 60)])
def test_camera_frame_is_mujocos_free_camera(azimuth, elevation):
    forward, up, right = video.camera_frame(azimuth, elevation)
    f, u = _camera_axes_of_mujoco(azimuth, elevation)
    assert np.allclose(forward, f, atol=1e-6) and np.allclose(up, u, atol=1e-6)   # float32 there
    assert np.allclose(right, np.cross(forward, up))


@pytest.mark.parametrize("name, forward, line", [
    ("triangle", (0, 0, -1), None),            # the x-y plane, seen from above
    ("passive-arm", (0, 1, 0), (1, 0, 0)),     # a line along x: the paper's side view
])
def test_a_bead_swimmer_is_seen_along_the_normal_of_its_plane(name, forward, line):
    from mjswim.swimmers import load_swimmer

    spec = load_swimmer(name)
    f, right, on_line = video.view_direction(spec.positions)
    assert np.allclose(f, forward)
    assert (on_line is None) == (line is None) and (line is None or np.allclose(np.abs(on_line), line))
    # The camera made from it looks that way, with the principal axis to the right in the frame.
    cf, _, cr = video.camera_frame(*video.camera_angles(f, right))
    assert np.allclose(cf, forward, atol=1e-12) and abs(cr @ right) == pytest.approx(1.0)


def test_view_direction_of_a_vertical_plane_a_3d_swimmer_and_a_line_along_y():
    from mjswim.swimmers import load_swimmer

    f, _, line = video.view_direction([[0, 0, 0], [1, 0, 0], [0, 0, 1]])   # the x-z plane
    assert np.allclose(f, [0, 1, 0]) and line is None
    x = load_swimmer("tetrahedron").positions
    f, _, line = video.view_direction(x)
    normal = np.linalg.svd(x - x.mean(axis=0))[2][2]       # the least-variance direction
    assert abs(f @ normal) == pytest.approx(1.0) and line is None and f[2] < 0   # from above
    f, _, line = video.view_direction([[0, 0, 0], [0, 1, 0], [0, 2, 0]])
    assert np.allclose(f, [0, 0, -1]) and np.allclose(np.abs(line), [0, 1, 0])


@pytest.fixture(scope="module")
def triangle():
    """The planar triangle swimmer (space layout) and its overdamped orbit."""
    return _model("triangle")


@pytest.mark.render
def test_bead_clip_follows_the_centroid_and_panel_traces_the_arm_loop(triangle):
    sw, orbit, _ = triangle
    settings = video.VideoSettings(width=192, height=144, frames_per_period=4, panel=True)
    clip = video.render(sw, 1, orbit=orbit, settings=settings)
    assert clip.shape == (5, 144, 192 + 144, 3)
    # The following camera keeps the swimmer in place; its shape changes within the period.
    masks = [_orange(f[:, :192]) for f in clip]
    assert all(m.sum() > 30 for m in masks)
    assert np.sum(masks[0] ^ masks[2]) > 10
    green = (clip[:, :, 192:, 1] > 100) & (clip[:, :, 192:, 0] < 80)
    assert green[-1].sum() > green[0].sum() + 30
    with pytest.raises(ParameterError, match="choose orbit or rest"):
        next(video.frames(sw, 1, orbit=orbit, start="rset", settings=settings))


def _orange(img):
    r, g, b = (img[..., k].astype(float) for k in range(3))
    return (r > 90) & (r > 1.25 * g) & (g > 1.3 * b)


@pytest.mark.render
def test_bead_python_force_renders_the_same_picture(triangle):
    _same_picture(triangle, "triangle", None)


def _text_of(model, periods=1.0):
    """The text overlay of a swimmer after ``periods`` periods of its orbit (no rendering)."""
    import mujoco

    from mjswim.engine import runner
    from mjswim.engine.swimmer import start_state

    sw, orbit, _ = model
    data = mujoco.MjData(sw.model)
    start_state(sw, data, orbit, "orbit")
    trace = video.Trace()
    trace.start(sw, 2)
    trace.record(sw, data)
    runner.run(sw, data, [int(periods * sw.steps_per_period)])
    trace.record(sw, data)
    from mjswim.outputs.video.frames import overlay_texts, turner

    camera = video.Camera.for_positions(sw.swimmer.positions)
    return overlay_texts(sw, data, trace, camera, video.VideoSettings(), turner(sw)), trace


def test_the_text_says_net_x_on_a_line_and_the_turn_otherwise(two_muscle, triangle):
    texts, trace = _text_of(two_muscle)
    assert texts["top-left"].splitlines()[:2] == ["t* = 6.28", "period 1.00"]
    assert "sigma1 = " in texts["top-left"] and "sigma2 = " in texts["top-left"]
    name, motion = texts["top-right"].splitlines()
    assert name == "table1, eps = 0.7"
    dx = trace.centroids[-1][0] - trace.centroids[0][0]
    assert motion == f"net x = {dx:+.4f} body lengths" and dx > 0
    assert "time runs down" in texts["bottom-left"]
    texts, trace = _text_of(triangle)
    assert "sigma" not in texts["top-left"] and "L1 = " in texts["top-left"]   # no muscle
    lines = texts["top-right"].splitlines()
    assert lines[0] == "triangle" and lines[1].startswith("net |d| = ")
    assert lines[2].startswith("turned ") and lines[2].endswith(" deg")
    assert "start positions" in texts["bottom-left"]


@pytest.mark.render
def test_a_planar_swimmer_reports_its_turn_and_no_delta_x(triangle, tmp_path):
    sw, orbit, _ = triangle
    settings = video.VideoSettings(width=96, height=72, frames_per_period=4)
    info = video.render_to_file(sw, 1, tmp_path / "t.png", orbit=orbit, settings=settings)
    assert info.frames == 1 and info.delta_x_total is None
    assert info.distance_total == pytest.approx(np.linalg.norm(info.displacement_total))
    assert info.distance_total > 0
    # One period of the orbit turns the triangle by the orbit's own rotation (finite St: 10%).
    assert info.angle_total == pytest.approx(np.linalg.norm(orbit.rotation), rel=0.1)
