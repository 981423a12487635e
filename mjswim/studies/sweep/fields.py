"""Fields of a swimmer file that a sweep varies, named by their path in the file.

``spheres[i].radius``, ``spheres[i].position[k]``, ``arms[k].rest`` / ``stiffness`` /
``damping`` (spring), ``arms[k].rest`` / ``Js`` / ``Jp`` / ``K`` / ``forcing[h][1]`` /
``forcing[h][2]`` (muscle: a_j, b_j of its harmonic h); not a prescribed arm's rest,
amplitude or phase, nor the position of a sphere it joins, since the file's positions must
agree with the stroke at t* = 0 (:func:`field_problem`).  A file is handled as
:meth:`mjswim.swimmers.SwimmerSpec.as_dict` gives it.
"""

from __future__ import annotations

import copy
import re

from .errors import SweepError

_FIELD = re.compile(r"^(spheres|arms)\[(\d+)\]\.([A-Za-z_]\w*)((?:\[\d+\])*)$")
#: The numeric fields of each arm kind that a sweep may vary.
ARM_FIELDS = {"spring": ("rest", "stiffness", "damping"), "muscle": ("rest", "Js", "Jp", "K"),
              "prescribed": ()}
FIELD_EXAMPLES = "e.g. arms[2].stiffness, spheres[0].radius, spheres[1].position[0]"


def is_field_name(name: str) -> bool:
    """Whether ``name`` is written as a field path (whatever the file)."""
    return _FIELD.match(name) is not None


def field_path(name: str) -> tuple:
    """The keys of a swimmer file's field ``name`` (``arms[2].stiffness`` -> ``("arms", 2,
    "stiffness")``), or a SweepError if ``name`` is not written as a field path."""
    m = _FIELD.match(name)
    if m is None:
        raise SweepError(f"{name!r} is not a field of a swimmer file: write spheres[I].FIELD or "
                         f"arms[K].FIELD ({FIELD_EXAMPLES})")
    tail = tuple(int(k) for k in re.findall(r"\[(\d+)\]", m.group(4)))
    return (m.group(1), int(m.group(2)), m.group(3)) + tail


def field_problem(swimmer: dict, name: str) -> str | None:
    """Why ``name`` is not a field of ``swimmer`` that a sweep can vary, or None if it is."""
    try:
        top, i, key, *tail = field_path(name)
    except SweepError as err:
        return str(err)
    items = swimmer[top]
    if i >= len(items):
        return f"{name}: the swimmer has {len(items)} {top} (indices 0 to {len(items) - 1})"
    item, where = items[i], f"{top}[{i}]"
    if top == "spheres":
        if key == "radius" and not tail:
            return None
        if key == "position" and len(tail) == 1 and tail[0] < 3:
            fixed = [k for k, arm in enumerate(swimmer["arms"])
                     if arm["kind"] == "prescribed" and i in arm["spheres"]]
            if fixed:
                return (f"{name}: sphere {i} is joined by the prescribed arms[{fixed[0]}], whose "
                        "length at t* = 0 fixes where it is: write one file per configuration "
                        "instead")
            return None
        return f"{name}: a sphere's numeric fields are radius and position[0], [1], [2]"
    kind = item["kind"]
    if kind == "prescribed" and key in ("rest", "amplitude", "phase") and not tail:
        return (f"{name}: a prescribed arm's rest, amplitude and phase fix its length at t* = 0, "
                "which the file's positions must match: write one file per stroke instead")
    if kind == "muscle" and key == "forcing":
        if len(tail) == 2 and tail[0] < len(item["forcing"]) and tail[1] in (1, 2):
            return None
        return (f"{name}: {where}.forcing[h][1] and [h][2] are a_j and b_j of its harmonic h "
                f"(h from 0 to {len(item['forcing']) - 1}; [h][0] is the index j)")
    if key in ARM_FIELDS[kind] and not tail:
        return None
    names = list(ARM_FIELDS[kind]) + (["forcing[h][1]", "forcing[h][2]"] if kind == "muscle" else [])
    return (f"{name}: not a numeric field of {where}, a {kind} arm (its fields to sweep: "
            f"{', '.join(names) or 'none'})")


def with_field(swimmer: dict, name: str, value) -> dict:
    """A copy of the file ``swimmer`` with field ``name`` set to ``value`` (a number; None
    marks a swept field in a file's record)."""
    out = copy.deepcopy(swimmer)
    keys = field_path(name)
    node = out
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = None if value is None else float(value)
    return out


__all__ = ["ARM_FIELDS", "FIELD_EXAMPLES", "field_path", "field_problem", "with_field",
           "is_field_name"]
