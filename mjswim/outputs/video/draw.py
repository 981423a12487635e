"""Drawing primitives of a frame: tension colours, zigzags, polylines in pixels, the shape-loop
panel and the text overlay.  numpy, with matplotlib (the panel's axes, the font) and Pillow
(the text) imported when first used; no MuJoCo.
"""

from __future__ import annotations

import math

import numpy as np

# Colours (RGBA, 0..1).
SLACK = np.array([0.62, 0.62, 0.62, 1.0])
PULL = np.array([0.85, 0.08, 0.08, 1.0])
PUSH = np.array([0.10, 0.30, 0.90, 1.0])
MARK = np.array([0.15, 0.15, 0.15, 1.0])
TRACE = np.array([0.05, 0.55, 0.25, 1.0])


def tension_colour(tau: float, scale: float) -> np.ndarray:
    """RGBA for tension ``tau``: grey at 0, red when pulling (tau > 0), blue when pushing,
    saturated at ``|tau| = scale``."""
    s = float(np.clip(tau / scale, -1.0, 1.0)) if scale > 0 else 0.0
    end = PULL if s > 0 else PUSH
    return (1.0 - abs(s)) * SLACK + abs(s) * end


def zigzag(p: np.ndarray, q: np.ndarray, amplitude: float, coils: int,
           across=(0.0, 0.0, 1.0)) -> np.ndarray:
    """Points (2 coils + 1, 3) of a zigzag spring from p to q, its teeth ``amplitude`` along the
    unit vector ``across``."""
    n = 2 * coils
    s = np.linspace(0.0, 1.0, n + 1)
    pts = p[None, :] + s[:, None] * (q - p)[None, :]
    off = np.zeros(n + 1)
    off[1:-1:2], off[2:-1:2] = amplitude, -amplitude
    pts += off[:, None] * np.asarray(across, float)[None, :]
    return pts


def polyline_pixels(shape: tuple[int, int], xy: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the pixels of an image of ``shape`` (h, w) that a polyline through
    ``xy`` (pixel coordinates: column, row) of half-width ``radius`` covers."""
    xy = np.asarray(xy, float)
    if len(xy) == 0:
        return np.empty(0, int), np.empty(0, int)
    if len(xy) == 1:
        pts = xy
    else:
        seg = np.diff(xy, axis=0)
        lens = np.maximum(np.ceil(np.hypot(seg[:, 0], seg[:, 1]) * 2).astype(int), 1)
        pts = np.concatenate([xy[k] + np.linspace(0, 1, n, endpoint=False)[:, None] * seg[k]
                              for k, n in enumerate(lens)] + [xy[-1:]])
    h, w = shape
    r = max(radius, 0.5)
    ri = int(math.ceil(r))
    dy, dx = np.mgrid[-ri:ri + 1, -ri:ri + 1]
    disc = (dx**2 + dy**2) <= r * r + 0.25
    dx, dy = dx[disc], dy[disc]
    cols = np.rint(pts[:, 0]).astype(int)[:, None] + dx[None, :]
    rows = np.rint(pts[:, 1]).astype(int)[:, None] + dy[None, :]
    ok = (cols >= 0) & (cols < w) & (rows >= 0) & (rows < h)
    return rows[ok], cols[ok]


def draw_polyline(img: np.ndarray, xy: np.ndarray, colour, radius: float) -> None:
    """Draw a polyline in pixel coordinates (column, row) into ``img`` (h, w, 3) in place."""
    rows, cols = polyline_pixels(img.shape[:2], xy, radius)
    img[rows, cols] = np.asarray(colour, np.uint8)[:3]


class ShapePanel:
    """The (Lambda_1, Lambda_2) plane beside the frame: the reference loop and the axes drawn
    once with matplotlib, the loop traced so far and the current point added per frame with
    numpy.  The reference is laid over the trace in every frame (a thin dark line on the thick
    green one), so that the trace never hides it."""

    TRACED = (20, 140, 60)
    CURRENT = (200, 20, 20)
    REFERENCE = "0.15"

    def __init__(self, size: int, loop: np.ndarray, label: str,
                 axes: tuple[str, str] = (r"$\Lambda_1$", r"$\Lambda_2$")):
        import matplotlib.colors
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D

        dpi = 100.0
        fig = Figure(figsize=(size / dpi, size / dpi), dpi=dpi)
        canvas = FigureCanvasAgg(fig)
        small = size < 200
        ax = fig.add_axes((0.2, 0.17, 0.75, 0.73) if not small else (0.02, 0.02, 0.96, 0.96))
        ref_style = dict(color=self.REFERENCE, lw=1.2 if not small else 0.8)
        line, = ax.plot(loop[0], loop[1], **ref_style)
        pad = 0.15 * max(np.ptp(loop[0]), np.ptp(loop[1]), 1e-3)
        ax.set_xlim(loop[0].min() - pad, loop[0].max() + pad)
        ax.set_ylim(loop[1].min() - pad, loop[1].max() + pad)
        if small:
            ax.set_xticks([])
            ax.set_yticks([])
        else:
            fs = max(6.0, size / 48)
            ax.set_xlabel(axes[0], fontsize=fs)
            ax.set_ylabel(axes[1], fontsize=fs)
            ax.tick_params(labelsize=0.8 * fs)
            ax.set_title("shape loop", fontsize=fs)
            # Proxies: the legend is the same in both drawings below, so that they differ only
            # by the reference loop itself.
            ax.legend(handles=[Line2D([], [], label=label, **ref_style),
                               Line2D([], [], color=np.array(self.TRACED) / 255, lw=2.5,
                                      label="MuJoCo, traced so far")],
                      loc="upper right", fontsize=0.7 * fs, frameon=False)
        canvas.draw()
        with_loop = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
        line.set_visible(False)
        canvas.draw()
        self.background = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
        # The reference loop's coverage per pixel (alpha, from its anti-aliased drawing over
        # the background), so that it can be laid over the trace in every frame.
        ref = np.array(matplotlib.colors.to_rgb(self.REFERENCE)) * 255
        bg = self.background.astype(float)
        alpha = np.clip(((bg - with_loop).sum(axis=-1)) / np.maximum((bg - ref).sum(axis=-1), 1.0),
                        0.0, 1.0)
        self._on_top = np.nonzero(alpha > 0)
        self._alpha = alpha[self._on_top][:, None]
        self._ref = ref
        self._transform = ax.transData
        self._height = self.background.shape[0]
        self.radius = max(1.0, size / 160)
        self._layer = self.background.copy()
        self._last = None

    def pixels(self, Lambda: np.ndarray) -> np.ndarray:
        """Pixel coordinates (column, row) of points ``Lambda`` (n, 2)."""
        xy = self._transform.transform(np.asarray(Lambda, float).reshape(-1, 2))
        xy[:, 1] = self._height - xy[:, 1]
        return xy

    def extend(self, Lambda: np.ndarray) -> None:
        """Add the points ``Lambda`` (n, 2) to the traced loop (drawn once, onto a kept layer,
        so that a long video costs the same per frame)."""
        xy = self.pixels(Lambda)
        if not len(xy):
            return
        if self._last is not None:
            xy = np.vstack([self._last, xy])
        draw_polyline(self._layer, xy, self.TRACED, self.radius)
        self._last = xy[-1:]

    def image(self) -> np.ndarray:
        """The panel now: the traced loop, the reference over it, the current point on top."""
        img = self._layer.copy()
        under = img[self._on_top].astype(float)
        img[self._on_top] = np.rint(under + self._alpha * (self._ref - under)).astype(np.uint8)
        if self._last is not None:
            draw_polyline(img, self._last, self.CURRENT, 3 * self.radius)
        return img


_FONT_CACHE: dict = {}


def _font(px: int):
    """DejaVu Sans (shipped with matplotlib) at ``px`` pixels, for the text drawn on a frame."""
    if px not in _FONT_CACHE:
        from matplotlib import font_manager
        from PIL import ImageFont

        path = font_manager.findfont(font_manager.FontProperties(family="DejaVu Sans"))
        _FONT_CACHE[px] = ImageFont.truetype(path, px)
    return _FONT_CACHE[px]


def draw_texts(img: np.ndarray, texts: dict, height: int) -> np.ndarray:
    """``img`` with text blocks drawn in its corners (Pillow, light on the dark background).
    ``texts``: ``{"top-left": ..., "top-right": ..., "bottom-left": ..., "bottom-right": ...}``,
    each a string of lines; ``height``: the frame height the font is sized by."""
    if not texts:
        return img
    from PIL import Image, ImageDraw

    pil = Image.fromarray(img)
    draw = ImageDraw.Draw(pil)
    font = _font(max(9, int(round(height / 36))))
    pad = max(4, height // 60)
    w, h = pil.size
    for corner, text in texts.items():
        box = draw.multiline_textbbox((0, 0), text, font=font, spacing=3)
        tw, th = box[2] - box[0], box[3] - box[1]
        x = pad if corner.endswith("left") else w - pad - tw
        y = pad if corner.startswith("top") else h - pad - th
        draw.multiline_text((x - box[0], y - box[1]), text, fill=(235, 235, 235), font=font, spacing=3,
                            align="left" if corner.endswith("left") else "right")
    return np.asarray(pil)


__all__ = ["tension_colour", "zigzag", "polyline_pixels", "draw_polyline", "ShapePanel", "draw_texts",
           "SLACK", "PULL", "PUSH", "MARK", "TRACE"]
