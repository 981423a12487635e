"""The sweep's CSV: its meta line, header and rows, written and read back with every field
checked.

The file starts with ``#`` comment lines holding the metadata as JSON (``# meta: {...}``); the
first non-comment line is the header (``pandas.read_csv(path, comment="#")`` reads it), then one
row per grid point in the canonical order of the points (:func:`~.grid.point_order`).  Cells
are Python's ``repr`` of the floats (they round-trip), empty where a column does not apply,
``nan`` where a point failed; ``error`` is the reason, empty where it did not fail.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...forcing import Forcing
from ...params import VARIANTS, ParameterError
from ...settings import MOBILITIES, ROUTES
from .columns import TEXT_COLUMNS, never_filled
from .errors import SweepError
from .fields import FIELD_EXAMPLES, is_field_name
from .grid import (PARAM_NAMES, PASSIVE_ARM, PASSIVE_NAMES, PLACEMENT_NAMES, SWEEP_VARIANTS,
                   SWEEPABLE, SWIMMER, Axis)

FORMAT = "mjswim-sweep"
#: Version 3: delta_x is the exact mean on every route, the paper's formula delta_x_paper
#: (versions 1 and 2 held the paper's formula in delta_x); the meta line's ``fixed``.
FORMAT_VERSION = 3
META_PREFIX = "# meta: "


def header_text(meta: dict, columns: list[str]) -> str:
    """The comment lines, the meta line and the header of a sweep file."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(columns)
    return ("# mjswim sweep: one row per grid point; metadata as JSON on the next line\n"
            + META_PREFIX + json.dumps(meta, sort_keys=True) + "\n" + buf.getvalue())


def format_cell(value) -> str:
    """A cell's text: empty for None (the column does not apply), the text of an error,
    ``repr`` of a number (it round-trips)."""
    if value is None:
        return ""
    if isinstance(value, str):
        return value
    return repr(float(value))


class RowFormatter:
    """One CSV row as text; one csv.writer reused (cheaper than a writer per row)."""

    def __init__(self):
        self._writer = csv.writer(self, lineterminator="\n")
        self._text = ""

    def write(self, text: str) -> None:
        self._text = text

    def __call__(self, cells) -> str:
        self._writer.writerow(cells)
        return self._text


def cell_value(text: str) -> float:
    """A numeric cell as a float: NaN for an empty cell (a column that does not apply)."""
    return float(text) if text != "" else math.nan


def _states():
    from ...models.trajectory import STATES
    return STATES


def value_of(name: str, text: str) -> float:
    """A cell as a number to plot: a numeric cell's value; a ``state`` its index in
    :data:`mjswim.models.trajectory.STATES` (NaN for a failed point)."""
    if name == "state":
        states = _states()
        return float(states.index(text)) if text in states else math.nan
    return cell_value(text)


@dataclass
class SweepFile:
    """A sweep's CSV: metadata comment lines, header, rows (dicts of the cells' text)."""

    path: Path
    meta: dict
    columns: list[str]
    rows: list[dict]

    @property
    def inputs(self) -> list[str]:
        return list(self.meta["inputs"])

    @property
    def outputs(self) -> list[str]:
        """The output columns but ``error``."""
        return [c for c in self.meta["outputs"] if c != "error"]

    @property
    def never_filled(self) -> tuple[str, ...]:
        """Output columns the file's route leaves empty at every point
        (:func:`mjswim.studies.sweep.columns.never_filled`)."""
        return never_filled(self.meta["route"], self.meta["mobility"])

    def filled(self, name: str) -> bool:
        """Whether some row has a value (not an empty cell) in column ``name``."""
        return any(r[name] != "" for r in self.rows)

    def column(self, name: str) -> np.ndarray:
        if name not in self.columns:
            raise SweepError(f"{self.path}: no column {name!r}; columns are {', '.join(self.columns)}")
        if name in TEXT_COLUMNS:
            return np.array([r[name] for r in self.rows], dtype=object)
        return np.array([cell_value(r[name]) for r in self.rows], float)


# -- reading -------------------------------------------------------------------------------------

def _bad_meta(path, field: str, problem: str) -> SweepError:
    return SweepError(f"{path}: the '# meta:' line's field {field!r} {problem} (the file is "
                      "damaged or was not written by mjswim sweep)")


def _axis_from_meta(d, path, where: str) -> Axis:
    if not isinstance(d, dict) or not isinstance(d.get("name"), str):
        raise _bad_meta(path, where, "must be an object with a 'name'")
    try:
        return Axis.from_dict(d)
    except SweepError as err:
        raise _bad_meta(path, where, f"is not a valid axis ({err})") from None
    except (KeyError, TypeError, ValueError, IndexError) as err:
        raise _bad_meta(path, where, f"is not a grid axis ({type(err).__name__}: {err})") from None


def _number(v) -> bool:
    return not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)


def check_meta(meta, path) -> None:
    """Every field of the meta line that the readers use, with a message naming the field."""
    if not isinstance(meta, dict):
        raise SweepError(f"{path}: the '# meta:' line must hold a JSON object")
    if meta.get("format") != FORMAT:
        raise SweepError(f"{path} is not an mjswim sweep file (its '# meta:' line has format "
                         f"{meta.get('format')!r}, not {FORMAT!r})")
    version = meta.get("version")
    if version in (1, 2):
        raise SweepError(f"{path} was written by an earlier mjswim (format version {version}, "
                         "whose delta_x column is the paper's formula, delta_x_paper now): its "
                         f"columns mean something else; rerun the sweep into a new file")
    if version != FORMAT_VERSION:
        raise _bad_meta(path, "version", f"is {version!r}; this mjswim reads version {FORMAT_VERSION}")
    for name, choices in (("route", ROUTES), ("variant", SWEEP_VARIANTS), ("mobility", MOBILITIES)):
        if meta.get(name) not in choices:
            raise _bad_meta(path, name, f"is {meta.get(name)!r}, not one of {', '.join(choices)}")
    variant = meta["variant"]
    paper = variant in VARIANTS
    inputs = meta.get("inputs")
    names, what = {PASSIVE_ARM: (PASSIVE_NAMES, ", ".join(PASSIVE_NAMES)),
                   SWIMMER: (None, f"eps or fields of the swimmer file, {FIELD_EXAMPLES}")}.get(
        variant, (SWEEPABLE, ", ".join(SWEEPABLE)))

    def known(n) -> bool:
        if names is not None:
            return n in names
        return isinstance(n, str) and (n == "eps" or n in PLACEMENT_NAMES or is_field_name(n))

    if (not isinstance(inputs, list) or not inputs or len(set(map(str, inputs))) != len(inputs)
            or not all(known(n) for n in inputs)):
        raise _bad_meta(path, "inputs", f"is {inputs!r}, not a list of distinct swept names ({what})")
    eps = meta.get("eps")
    if not (eps is None or _number(eps)):
        raise _bad_meta(path, "eps", f"is {eps!r}, not a finite number or null")
    if paper and eps is None and "eps" not in inputs:
        raise _bad_meta(path, "eps", "is null but eps is not swept")
    outputs = meta.get("outputs")
    if not isinstance(outputs, list) or not all(isinstance(o, str) for o in outputs) \
            or not outputs or outputs[-1] != "error":
        raise _bad_meta(path, "outputs", f"is {outputs!r}, not a list of column names ending "
                        "in 'error'")
    base = meta.get("base")
    base_names = {PASSIVE_ARM: PASSIVE_NAMES, SWIMMER: ()}.get(variant, PARAM_NAMES)
    if not isinstance(base, dict) or any(k not in base_names or not _number(v) for k, v in base.items()):
        raise _bad_meta(path, "base", f"is {base!r}, not an object of numbers named "
                        f"{', '.join(base_names) or '(none)'}")
    fixed = meta.get("fixed")
    if not isinstance(fixed, dict) or any(
            not (_number(v) or (isinstance(v, list) and all(_number(x) for x in v)))
            for v in fixed.values()) or set(fixed) & set(inputs):
        raise _bad_meta(path, "fixed", f"is {fixed!r}, not an object of numbers named by what "
                        "is not swept")
    forcing = meta.get("forcing")
    if paper:
        if not isinstance(forcing, dict) or not set(forcing) <= {"arm1", "arm2"}:
            raise _bad_meta(path, "forcing", f"is {forcing!r}, not {{'arm1': [...], 'arm2': [...]}}")
        try:
            Forcing(arm1=forcing.get("arm1", ()), arm2=forcing.get("arm2", ()))
        except (ParameterError, TypeError, ValueError) as err:
            raise _bad_meta(path, "forcing", f"is not a valid forcing ({err})") from None
    elif forcing is not None:
        raise _bad_meta(path, "forcing", f"is {forcing!r}: the {variant} sweep has none (null)")
    if variant == SWIMMER and not isinstance(meta.get("swimmer"), dict):
        raise _bad_meta(path, "swimmer", "must hold the swimmer file (an object)")
    if not isinstance(meta.get("options"), dict):
        raise _bad_meta(path, "options", f"is {meta.get('options')!r}, not an object")
    grids = [("grid", meta.get("grid"))]
    extended = meta.get("extended", [])
    if not isinstance(extended, list):
        raise _bad_meta(path, "extended", "must be a list of grids")
    grids += [(f"extended[{k}]", g) for k, g in enumerate(extended)]
    for label, grid in grids:
        if not isinstance(grid, list) or len(grid) != len(inputs):
            raise _bad_meta(path, label, f"must be a list of {len(inputs)} axes, one per input")
        axis_names = [_axis_from_meta(d, path, f"{label}[{k}]").name for k, d in enumerate(grid)]
        if axis_names != inputs:
            raise _bad_meta(path, label, f"names the axes {axis_names}, not the inputs {inputs}")
    log = meta.get("log")
    if not isinstance(log, list) or any(n not in inputs for n in log):
        raise _bad_meta(path, "log", f"is {log!r}, not a list of swept inputs")


def read_sweep(path: str | Path) -> SweepFile:
    """Read a sweep CSV written by :func:`mjswim.studies.sweep.run_sweep`, checking the meta
    line, the header and every row (a :class:`SweepError` naming the file, the line and the
    field).  A last line without its newline (a file cut by a crash of the disk) is dropped."""
    path = Path(path)
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as err:
        raise SweepError(f"cannot read {path}: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise SweepError(f"{path} is not an mjswim sweep file (not UTF-8 text)") from None
    if not text.strip():
        raise SweepError(f"{path} is empty, not an mjswim sweep file")
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]   # a torn last line
    meta = None
    body = []
    for number, line in enumerate(text.splitlines(), start=1):
        if line.startswith("#"):
            if line.startswith(META_PREFIX):
                try:
                    meta = json.loads(line[len(META_PREFIX):])
                except json.JSONDecodeError as err:
                    raise SweepError(f"{path} line {number}: the '# meta:' line is not valid JSON "
                                     f"({err.msg} at column {err.colno + len(META_PREFIX)}): the "
                                     "file is damaged; restore it or use another file") from None
        elif line.strip():
            body.append((number, line))
    if meta is None:
        raise SweepError(f"{path} is not an mjswim sweep file (no '# meta:' line)")
    check_meta(meta, path)
    if not body:
        raise SweepError(f"{path}: no header line under the '# meta:' line")
    header_number, header = body[0]
    columns = next(csv.reader([header]))
    expected = list(meta["inputs"]) + list(meta["outputs"])
    if columns != expected:
        raise SweepError(f"{path} line {header_number}: the header {','.join(columns)} does not "
                         f"match the meta line's inputs and outputs {','.join(expected)}")
    rows = []
    numeric = [c for c in columns if c not in TEXT_COLUMNS]
    states = set(_states()) | {"nan"}
    for number, line in body[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(columns):
            raise SweepError(f"{path} line {number}: {len(cells)} fields, the header has "
                             f"{len(columns)} (the row is damaged: delete that line)")
        row = dict(zip(columns, cells))
        if "state" in row and row["state"] not in states:
            raise SweepError(f"{path} line {number}: column state is {row['state']!r}, not one of "
                             f"{', '.join(sorted(states))} (the row is damaged: delete that line)")
        for name in numeric:
            try:
                value = cell_value(row[name])
            except ValueError:
                raise SweepError(f"{path} line {number}: column {name} is {row[name]!r}, not a "
                                 "number (the row is damaged: delete that line)") from None
            if name in meta["inputs"] and not math.isfinite(value):
                raise SweepError(f"{path} line {number}: the swept input {name} is "
                                 f"{row[name]!r}, not a finite number")
        rows.append(row)
    return SweepFile(path=path, meta=meta, columns=columns, rows=rows)


__all__ = ["FORMAT", "FORMAT_VERSION", "SweepFile", "read_sweep", "check_meta", "header_text",
           "format_cell", "cell_value", "value_of", "RowFormatter"]
