"""sweep-plot's figures: the tick labels of a log axis do not overlap."""

import pytest

from mjswim.studies.sweep import Sweep, parse_axis, read_sweep, run_sweep, select

pytest.importorskip("matplotlib")


def _overlaps(fig, shown_tick_labels):
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = []
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            labels = shown_tick_labels(axis)
            boxes = [t.get_window_extent(renderer) for t in labels]
            found += [(labels[i].get_text(), labels[j].get_text())
                      for i in range(len(boxes)) for j in range(i + 1, len(boxes))
                      if boxes[i].overlaps(boxes[j])]
    return found


@pytest.mark.parametrize("grid", ["H=3:30:4", "H=1.5:2.5:3", "H=0.01:1000:6", "H=1e-6:1e6:5"])
@pytest.mark.parametrize("heat", [False, True])
def test_log_axis_tick_labels_do_not_overlap(tmp_path, grid, heat):
    """A log-spaced H over a decade (matplotlib labels the minor ticks, 3x10^0 beside 4x10^0:
    they overlapped in the heat map, narrowed by its colour bar), a fraction of one, and many:
    the drawn labels' boxes are apart, and at least two remain on the axis."""
    import matplotlib.pyplot as plt

    from mjswim.cli.sweep import figure, shown_tick_labels

    out = tmp_path / "s.csv"
    run_sweep(Sweep("theory", "muscle-spring"), [parse_axis("eps=0.1:0.7:3"), parse_axis(grid, ["H"])],
              out, workers=1)
    fig = figure(select(read_sweep(out), "H", "eps" if heat else None))
    try:
        assert _overlaps(fig, shown_tick_labels) == []
        assert len(shown_tick_labels(fig.axes[0].xaxis)) >= 2
    finally:
        plt.close(fig)
