"""The keys of a swimmer file, as one table (:data:`FILE_KEYS`), and the checks of its values.

The reader in :mod:`mjswim.swimmers` takes the allowed keys, the required keys and the defaults
from :data:`FILE_KEYS`, and the documentation's format page is generated from it, so the table
is the format.  :func:`number`, :func:`check_keys` and :func:`show` are the checks every field
goes through (one line naming the field: ``arms[2].stiffness: must be a number >= 0, got "x"``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from .errors import ParameterError
from .settings import MOBILITIES

ARM_KINDS = ("prescribed", "spring", "muscle")


def show(value) -> str:
    """A value as the file would spell it (JSON), for error messages."""
    try:
        text = json.dumps(value)
    except (TypeError, ValueError):
        text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def number(value, name: str, *, minimum: float | None = None, strict: bool = False) -> float:
    """``value`` as a finite float (bools are not numbers), at least (or above) ``minimum``."""
    bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ParameterError(f"{name}: must be a finite number{bound}, got {show(value)}")
    value = float(value)
    if minimum is not None and (value < minimum or (strict and value == minimum)):
        raise ParameterError(f"{name}: must be a number{bound}, got {show(value)}")
    return value


def check_keys(data, path: str, section: str) -> None:
    """Check that ``data`` is an object with the keys of ``FILE_KEYS[section]``: none unknown,
    none of the required ones missing."""
    what = path or "the swimmer file"
    if not isinstance(data, dict):
        raise ParameterError(f"{what}: must be a JSON object, got {show(data)}")
    keys = FILE_KEYS[section]
    allowed = tuple(k.name for k in keys)
    required = tuple(k.name for k in keys if k.required)
    for key in data:
        if key not in allowed:
            raise ParameterError(f"{path + '.' if path else ''}{key}: unknown key (allowed here: "
                                 f"{', '.join(allowed)})")
    for key in required:
        if key not in data:
            raise ParameterError(f"{path + '.' if path else ''}{key}: missing")


# -- the file's keys -----------------------------------------------------------------------------

#: The default of a key that has none (it must be given).
REQUIRED = object()


@dataclass(frozen=True)
class FileKey:
    """One key of a swimmer file: its JSON type, its unit (in the package's dimensionless units:
    lengths in l, time t* = omega t, tensions in mu omega l^2), its default (:data:`REQUIRED`
    where it must be given) and the rule it must meet.  The reader takes the allowed, the
    required keys and the defaults from :data:`FILE_KEYS`, so this table is the format."""

    name: str
    type: str
    unit: str
    rule: str
    default: object = REQUIRED

    @property
    def required(self) -> bool:
        return self.default is REQUIRED


_ARM_PAIR = FileKey("spheres", "[int, int]", "-", "two different sphere indices, 0 to N - 1; no "
                    "pair joined twice")
_REST = FileKey("rest", "number", "l", "> 0; longer than the radii sum of its spheres")

#: The keys of each object of a swimmer file, by section: ``file`` (the top level), ``sphere``
#: (an entry of ``spheres``), ``prescribed``, ``spring``, ``muscle`` (an entry of ``arms`` of
#: that ``kind``) and ``bend`` (an entry of ``bends``).  Order: as a file lists them.
FILE_KEYS: dict[str, tuple[FileKey, ...]] = {
    "file": (
        FileKey("description", "string", "-", "free text", ""),
        FileKey("mobility", "string", "-", f"one of {', '.join(MOBILITIES)} (the wall "
                f"mobilities: a no-slip wall at z = 0, every sphere above it)", "oseen"),
        FileKey("spheres", "list of sphere objects", "-", "at least 2; no two overlapping at "
                "t* = 0; each joined to another by an arm"),
        FileKey("arms", "list of arm objects", "-", "at least 1; each with a kind, one of "
                f"{', '.join(ARM_KINDS)}"),
        FileKey("bends", "list of bend objects", "-", "each within one swimmer (spheres joined "
                "by arms)", []),
    ),
    "sphere": (
        FileKey("radius", "number", "l", "> 0"),
        FileKey("position", "[number, number, number]", "l", "the centre at t* = 0; each "
                "prescribed arm's length there equal to its spheres' distance (to "
                "LENGTH_TOLERANCE relative)"),
    ),
    "prescribed": (
        _ARM_PAIR,
        FileKey("kind", "string", "-", '"prescribed": L = rest + amplitude cos(t* + phase)'),
        FileKey("rest", "number", "l", "> 0; rest - amplitude longer than the radii sum of its "
                "spheres"),
        FileKey("amplitude", "number", "l", ">= 0 and < rest", 0.0),
        FileKey("phase", "number", "rad", "finite", 0.0),
    ),
    "spring": (
        _ARM_PAIR,
        FileKey("kind", "string", "-", '"spring": tension stiffness (L - rest) + damping L\''),
        _REST,
        FileKey("stiffness", "number", "mu omega l", ">= 0; not 0 with damping 0"),
        FileKey("damping", "number", "mu l", ">= 0", 0.0),
    ),
    "muscle": (
        _ARM_PAIR,
        FileKey("kind", "string", "-", '"muscle": the Hill arm, tau\' = -(Js + Jp) tau + '
                "Js eps sigma~ + Jp K (L - rest) + K L'"),
        _REST,
        FileKey("Js", "number", "omega", "> 0 (series rate)"),
        FileKey("Jp", "number", "omega", "> 0 (parallel rate)"),
        FileKey("K", "number", "mu omega l", "> 0 (series stiffness)"),
        FileKey("forcing", "list of [int, number, number]", "mu omega l^2 per unit eps",
                "harmonics [j, a_j, b_j] of sigma~ = sum a_j sin(j t*) + b_j cos(j t*): j an "
                "integer >= 1, each j once, not all coefficients 0"),
    ),
    "bend": (
        FileKey("spheres", "[int, int, int]", "-", "three different sphere indices [i, j, k] "
                "of one swimmer; the bend is at j"),
        FileKey("stiffness", "number", "mu omega l^3", "> 0; energy stiffness (1 + cos theta)"),
    ),
}


def default(section: str, name: str):
    """The default of key ``name`` of ``section`` in :data:`FILE_KEYS`."""
    key = next(k for k in FILE_KEYS[section] if k.name == name)
    if key.required:
        raise KeyError(f"{section}.{name} has no default: it is required")
    return key.default
