"""Figures, what covers what: the cross-check's loops fill their axes, and in the time series
the exact-mean curve lies over MuJoCo's markers (the video panel's reference loop over the
trace is tested in test_video.py).  Synthetic data, so no run is needed."""

import numpy as np
import pytest

from mjswim.forcing import table_forcing
from mjswim.params import table1
from mjswim.settings import PERIOD


def _comparison():
    from mjswim.studies.crosscheck import SwimmerComparison

    return SwimmerComparison("two-muscle", table1(), table_forcing("two-muscle"), 0.7)


def _shown(monkeypatch):
    from mjswim.outputs import plots

    shown, save = [], plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, path: (shown.append(fig), save(fig, path))[1])
    return shown


@pytest.mark.parametrize("wide", [True, False])
def test_the_loops_fill_their_axes(tmp_path, monkeypatch, wide):
    """Loops six times longer along one arm than the other: at equal scales they were a band
    across an empty square (a fifth of the axes' height).  Zoomed, the loops span most of both
    axes, a margin left around them and their labels."""
    import matplotlib.pyplot as plt

    from mjswim.outputs import plots

    t = np.linspace(0, 2 * np.pi, 401)
    comp = _comparison()
    for e in (0.1, 0.3, 0.5, 0.7):
        L = np.array([0.5 + 0.3 * e * np.cos(t), 0.5 + 0.05 * e * np.sin(t)])
        L = L if wide else L[::-1]
        comp.loops[e] = {"t": t, "ode": L, "leading_order": 1.02 * (L - 0.5) + 0.5, "realisable": True}
    shown = _shown(monkeypatch)
    assert plots.loops(comp, tmp_path / "loops.png") == []
    ax = shown[0].axes[0]
    outer = comp.loops[0.7]["ode"]
    for k, lim in enumerate((ax.get_xlim(), ax.get_ylim())):
        span = np.ptp(outer[k]) / (lim[1] - lim[0])
        assert 0.6 < span < 0.95, (k, span)
        assert lim[0] < outer[k].min() and lim[1] > outer[k].max()
    plt.close("all")


def test_the_exact_mean_curve_lies_over_mujocos_markers(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    from mjswim.outputs import plots

    t = np.linspace(0, 4 * PERIOD, 801)
    xi = 0.006 * t / PERIOD + 0.004 * np.sin(t)
    tau = np.stack([0.3 * np.sin(t), 0.12 * np.sin(t + 0.4)])
    comp = _comparison()
    comp.time_series = {"ode": {"t": t, "xi_paper": 0.8 * xi, "xi": xi, "tau": tau},
                        "mujoco": {"t": t, "xi": xi, "tau": tau},          # on the curves
                        "leading_order_tau": {"t": t, "tau": 1.05 * tau}}
    shown = _shown(monkeypatch)
    assert plots.time_series(comp, tmp_path / "ts.png") == []
    a1, a2 = shown[0].axes[:2]
    exact = next(ln for ln in a1.get_lines() if ln.get_label() == "ODE, exact Oseen mean")
    markers = next(ln for ln in a1.get_lines() if ln.get_label() == "MuJoCo (from rest)")
    assert exact.get_zorder() > markers.get_zorder() and markers.get_markerfacecolor() == "none"
    curves = [ln for ln in a2.get_lines() if ln.get_linestyle() not in ("None", "none")]
    dots = [ln for ln in a2.get_lines() if ln.get_linestyle() in ("None", "none")]
    assert len(curves) == 4 and len(dots) == 2
    assert min(ln.get_zorder() for ln in curves) > max(ln.get_zorder() for ln in dots)
    # In the picture: the exact-mean curve's green shows along its whole length.
    from PIL import Image

    with Image.open(tmp_path / "ts.png") as im:
        img = np.asarray(im.convert("RGB")).astype(int)
    xy = a1.transData.transform(np.column_stack([t[::40] / PERIOD, xi[::40]]))
    h = img.shape[0]
    green = (img[..., 1] > 110) & (img[..., 0] < 100) & (img[..., 2] < 100)
    seen = [green[int(h - y) - 1:int(h - y) + 2, int(x) - 1:int(x) + 2].any() for x, y in xy]
    assert all(seen), seen
    plt.close("all")
