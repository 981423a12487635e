"""What ``mjswim sweep-plot`` draws from a sweep file, without drawing it: the column to plot,
the rows kept by ``--where``, and the curves or the heat map's grid (matplotlib stays in the
command line)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .csvfile import SweepFile, value_of
from .errors import SweepError


def plottable(sf: SweepFile) -> list[str]:
    """The output columns of ``sf`` that some row has a value in."""
    return [c for c in sf.outputs if sf.filled(c)]


def default_output(sf: SweepFile) -> str:
    """``delta_x`` where the file has it, else ``distance`` (a swimmer off the x axis), else
    the first column with a value."""
    for name in ("delta_x", "distance"):
        if name in sf.columns and sf.filled(name):
            return name
    shown = plottable(sf)
    if not shown:
        raise SweepError(f"{sf.path} has no values to plot yet: run (or resume) the sweep first")
    return shown[0]


@dataclass(frozen=True)
class Selection:
    """The rows to draw: ``x`` (and ``y`` for a heat map) swept inputs, ``z`` the output,
    ``where`` the inputs held at a grid value (snapped to the nearest), ``others`` the inputs
    that still vary (one curve per combination)."""

    file: SweepFile
    x: str
    y: str | None
    z: str
    where: dict
    others: list
    rows: list

    @property
    def log(self) -> set:
        return set(self.file.meta.get("log", []))

    def curves(self) -> list[tuple[str | None, np.ndarray, np.ndarray]]:
        """(label, x, z) of each curve, x increasing; the label names the other inputs."""
        groups: dict = {}
        for r in self.rows:
            groups.setdefault(tuple((n, float(r[n])) for n in self.others), []).append(r)
        out = []
        for key, grp in sorted(groups.items()):
            grp.sort(key=lambda r: float(r[self.x]))
            label = ", ".join(f"{n}={v:.4g}" for n, v in key) or None
            out.append((label, np.array([float(r[self.x]) for r in grp]),
                        np.array([value_of(self.z, r[self.z]) for r in grp])))
        return out

    def grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(xs, ys, Z) of the heat map: Z[j, i] at (xs[i], ys[j]), NaN where there is no value."""
        xs = np.array(sorted({float(r[self.x]) for r in self.rows}))
        ys = np.array(sorted({float(r[self.y]) for r in self.rows}))
        Z = np.full((len(ys), len(xs)), np.nan)
        for r in self.rows:
            Z[np.searchsorted(ys, float(r[self.y])), np.searchsorted(xs, float(r[self.x]))] = \
                value_of(self.z, r[self.z])
        return xs, ys, Z

    @property
    def without_value(self) -> int:
        return sum(1 for r in self.rows if not math.isfinite(value_of(self.z, r[self.z])))

    def title(self) -> str:
        meta = self.file.meta
        what = (meta.get("name") or "swimmer file") if meta["variant"] == "swimmer" else meta["variant"]
        eps = "" if meta.get("eps") is None else f", eps={meta['eps']:g}"
        fixed = ", ".join(f"{n}={v:.4g}" for n, v in self.where.items())
        return f"{meta['route']} route, {what}{eps}" + (f", {fixed}" if fixed else "")


def _parse_where(items, inputs) -> dict:
    out = {}
    for text in items:
        name, sep, value = text.partition("=")
        if not sep or name not in inputs:
            raise SweepError(f"--where {text!r}: expected NAME=VALUE with NAME one of the swept "
                             f"inputs {', '.join(inputs)}")
        try:
            out[name] = float(value)
        except ValueError:
            raise SweepError(f"--where {text!r}: VALUE must be a number") from None
    return out


def select(sf: SweepFile, x: str, y: str | None = None, z: str | None = None,
           where=()) -> Selection:
    """The rows of ``sf`` to draw ``z`` over ``x`` (and ``y``), with ``where``'s
    ``NAME=VALUE`` filters; a :class:`SweepError` saying what to give instead."""
    inputs = sf.inputs
    for label, name in (("--x", x), ("--y", y)):
        if name is not None and name not in inputs:
            raise SweepError(f"{label} {name}: not a swept input of {sf.path} "
                             f"(swept: {', '.join(inputs)})")
    if y == x:
        raise SweepError("--x and --y must be different swept inputs")
    z = z or default_output(sf)
    if z not in sf.outputs:
        raise SweepError(f"--z {z}: choose an output of {sf.path}: {', '.join(plottable(sf))}")
    if not sf.filled(z):
        why = (f"the {sf.meta['route']} route leaves it empty" if z in sf.never_filled
               else "no row has a value in it")
        raise SweepError(f"--z {z}: {why} in {sf.path}; choose one of {', '.join(plottable(sf))}")
    rows = sf.rows
    fixed = _parse_where(where, inputs)
    for name, value in fixed.items():
        vals = np.array(sorted({float(r[name]) for r in rows}))
        nearest = vals[np.argmin(np.abs(vals - value))]
        rows = [r for r in rows if float(r[name]) == nearest]
        fixed[name] = float(nearest)
    shown = [x] + ([y] if y else [])
    others = [n for n in inputs if n not in shown and n not in fixed and len({r[n] for r in rows}) > 1]
    if y and others:
        raise SweepError(f"heat map of {x} x {y}: {', '.join(others)} also vary; fix them with "
                         f"--where {others[0]}=VALUE")
    if not rows:
        raise SweepError("no rows left to plot (check --where)")
    return Selection(sf, x, y, z, fixed, others, rows)


__all__ = ["Selection", "select", "plottable", "default_output"]
