"""Bead swimmers described by a file: spheres joined by prescribed, spring and muscle arms.

A swimmer file (JSON) holds, in the package's dimensionless units (mu = 1, t* = omega t, lengths
in the reference length, forces in mu omega l^2)::

    {"description": "...",
     "mobility": "oseen",
     "spheres": [{"radius": 0.05, "position": [0, 0, 0]}, ...],
     "arms": [
       {"spheres": [0, 1], "kind": "prescribed", "rest": 0.5, "amplitude": 0.05, "phase": 0.0},
       {"spheres": [1, 2], "kind": "spring", "rest": 0.5, "stiffness": 5.0, "damping": 0.0},
       {"spheres": [2, 3], "kind": "muscle", "rest": 0.5, "Js": 4, "Jp": 3, "K": 2,
        "forcing": [[1, 1.0, 0.0]]}]}

* a **prescribed** arm has length ``L = rest + amplitude cos(t* + phase)``;
* a **spring** arm pulls its spheres together with the tension
  ``stiffness (L - rest) + damping L'``;
* a **muscle** arm is the paper's Hill arm (eqs. ODEsystem4-5) along whatever direction it has:
  series spring ``K``, dashpot ``K/Js``, parallel spring ``Jp K / Js`` and the active tension
  ``eps sigma~(t*)`` with ``sigma~ = sum_j a_j sin(j t*) + b_j cos(j t*)`` (``forcing`` is the
  list of ``[j, a_j, b_j]``; ``eps`` is given when the swimmer is run).

An optional ``"bends": [{"spheres": [i, j, k], "stiffness": kb}, ...]`` adds bending springs
(:class:`BendSpec`): at sphere j, energy ``kb (1 + cos theta)`` of the angle between the
directions to i and k, zero when straight (a chain kept straight above a wall).

Positions are those at t* = 0; they must agree with every prescribed arm's length there.  A
positive tension pulls the two spheres of an arm towards each other.  The arms join the spheres
into connected groups: a file with several groups holds several swimmers (:attr:`SwimmerSpec.groups`).

:func:`load_swimmer` reads a file or a shipped example by name (:func:`example_names`); every
field is checked and a bad one gives a one-line :class:`~mjswim.errors.ParameterError` that
names it, e.g. ``arms[2].stiffness: must be a number >= 0, got "x"``.  :meth:`SwimmerSpec.as_dict`
gives the file back (the echo of a JSON output).
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Union

import numpy as np

from .errors import ParameterError
from .settings import FREE_SPACE_MOBILITIES, MOBILITIES
from .swimmer_keys import ARM_KINDS, check_keys, default, number, show

#: Tolerance on a prescribed arm's length at t* = 0 against the file's positions, relative to
#: the arm's length.  Tight, so that the start is on the stroke to well below the 1e-8 to which
#: the bead model reproduces the reduced model; give positions with full double precision.
LENGTH_TOLERANCE = 1e-9

_EXAMPLE_PACKAGE = "mjswim"
_EXAMPLE_FOLDER = "swimmer_files"


# -- specs ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SphereSpec:
    """One sphere: its radius and its centre at t* = 0."""

    radius: float
    position: tuple[float, float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", number(self.radius, "radius", minimum=0.0, strict=True))
        pos = self.position
        if isinstance(pos, np.ndarray):
            pos = pos.tolist()
        if not isinstance(pos, (list, tuple)) or len(pos) != 3:
            raise ParameterError(f"position: must be a list of 3 numbers, got {show(pos)}")
        object.__setattr__(self, "position", tuple(number(v, f"position[{k}]")
                                                   for k, v in enumerate(pos)))

    def as_dict(self) -> dict:
        return {"radius": self.radius, "position": list(self.position)}


def _sphere_pair(value) -> tuple[int, int]:
    if (not isinstance(value, (list, tuple)) or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(v, int) for v in value)):
        raise ParameterError(f"spheres: must be a list of two sphere indices, got {show(value)}")
    i, j = int(value[0]), int(value[1])
    if i == j:
        raise ParameterError(f"spheres: an arm joins two different spheres, got {show(list(value))}")
    return (i, j)


@dataclass(frozen=True)
class PrescribedArm:
    """An arm whose length is ``rest + amplitude cos(t* + phase)``; its tension is whatever it
    takes (solved from the prescribed rate)."""

    spheres: tuple[int, int]
    rest: float
    amplitude: float = default("prescribed", "amplitude")
    phase: float = default("prescribed", "phase")
    kind = "prescribed"

    def __post_init__(self) -> None:
        object.__setattr__(self, "spheres", _sphere_pair(self.spheres))
        object.__setattr__(self, "rest", number(self.rest, "rest", minimum=0.0, strict=True))
        object.__setattr__(self, "amplitude", number(self.amplitude, "amplitude", minimum=0.0))
        object.__setattr__(self, "phase", number(self.phase, "phase"))
        if self.amplitude >= self.rest:
            raise ParameterError(f"amplitude: must be below rest = {self.rest:g} (the arm's length "
                                 f"would reach zero), got {self.amplitude:g}")

    def length(self, t):
        """L(t*) = rest + amplitude cos(t* + phase)."""
        return self.rest + self.amplitude * np.cos(np.asarray(t, float) + self.phase)

    def rate(self, t):
        """L'(t*)."""
        return -self.amplitude * np.sin(np.asarray(t, float) + self.phase)

    def as_dict(self) -> dict:
        return {"spheres": list(self.spheres), "kind": self.kind, "rest": self.rest,
                "amplitude": self.amplitude, "phase": self.phase}


@dataclass(frozen=True)
class SpringArm:
    """A passive arm of tension ``stiffness (L - rest) + damping L'``."""

    spheres: tuple[int, int]
    rest: float
    stiffness: float
    damping: float = default("spring", "damping")
    kind = "spring"

    def __post_init__(self) -> None:
        object.__setattr__(self, "spheres", _sphere_pair(self.spheres))
        object.__setattr__(self, "rest", number(self.rest, "rest", minimum=0.0, strict=True))
        object.__setattr__(self, "stiffness", number(self.stiffness, "stiffness", minimum=0.0))
        object.__setattr__(self, "damping", number(self.damping, "damping", minimum=0.0))
        if self.stiffness == 0.0 and self.damping == 0.0:
            raise ParameterError("stiffness: a spring with stiffness 0 and damping 0 exerts no "
                                 "force; give stiffness > 0 or drop the arm")

    def as_dict(self) -> dict:
        return {"spheres": list(self.spheres), "kind": self.kind, "rest": self.rest,
                "stiffness": self.stiffness, "damping": self.damping}


def _harmonics(value) -> tuple[tuple[int, float, float], ...]:
    if not isinstance(value, (list, tuple)) or not value:
        raise ParameterError("forcing: a muscle needs a non-empty list of harmonics [j, a_j, b_j] "
                             f"(sigma~ = sum a_j sin(j t*) + b_j cos(j t*)), got {show(value)}")
    out, seen = [], set()
    for k, term in enumerate(value):
        where = f"forcing[{k}]"
        if not isinstance(term, (list, tuple)) or len(term) != 3:
            raise ParameterError(f"{where}: must be [j, a_j, b_j], got {show(term)}")
        j = term[0]
        if isinstance(j, float) and j.is_integer():
            j = int(j)
        if isinstance(j, bool) or not isinstance(j, int) or j < 1:
            raise ParameterError(f"{where}: the harmonic index j must be an integer >= 1 (sigma~ "
                                 f"has zero mean), got {show(term[0])}")
        if j in seen:
            raise ParameterError(f"{where}: harmonic j = {j} is given twice")
        seen.add(j)
        out.append((j, number(term[1], f"{where}[1]"), number(term[2], f"{where}[2]")))
    if all(a == 0.0 and b == 0.0 for _, a, b in out):
        raise ParameterError("forcing: every coefficient is zero; a muscle needs a non-zero forcing "
                             "(use a spring arm for a passive one)")
    return tuple(sorted(out))


@dataclass(frozen=True)
class MuscleArm:
    """The paper's Hill arm (eqs. ODEsystem4-5 in the arm's own direction): state its tension
    tau, ``tau' = -(Js + Jp) tau + Js eps sigma~ + Jp K (L - rest) + K L'``."""

    spheres: tuple[int, int]
    rest: float
    Js: float
    Jp: float
    K: float
    forcing: tuple[tuple[int, float, float], ...]
    kind = "muscle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "spheres", _sphere_pair(self.spheres))
        object.__setattr__(self, "rest", number(self.rest, "rest", minimum=0.0, strict=True))
        for name in ("Js", "Jp", "K"):
            object.__setattr__(self, name, number(getattr(self, name), name, minimum=0.0, strict=True))
        object.__setattr__(self, "forcing", _harmonics(self.forcing))

    def sigma_tilde(self, t: float) -> float:
        """sigma~(t*) of this arm (the active tension over eps)."""
        return sum(a * math.sin(j * t) + b * math.cos(j * t) for j, a, b in self.forcing)

    def as_dict(self) -> dict:
        return {"spheres": list(self.spheres), "kind": self.kind, "rest": self.rest, "Js": self.Js,
                "Jp": self.Jp, "K": self.K, "forcing": [list(h) for h in self.forcing]}


@dataclass(frozen=True)
class BendSpec:
    """A bending spring at sphere ``spheres[1]`` between the directions to ``spheres[0]`` and
    ``spheres[2]``: energy ``stiffness (1 + cos theta)``, zero when the three centres are in a
    straight line (theta = pi) and ``(stiffness / 2) phi^2`` for a small bend phi = pi - theta,
    so ``stiffness`` is the bending stiffness (torque per radian, mu omega l^3).  It keeps a
    chain straight without fighting its arms' lengths (a spring between the outer spheres would).
    Forces: :meth:`forces`."""

    spheres: tuple[int, int, int]
    stiffness: float
    kind = "bend"

    def __post_init__(self) -> None:
        v = self.spheres
        if (not isinstance(v, (list, tuple)) or len(v) != 3
                or any(isinstance(k, bool) or not isinstance(k, int) for k in v)):
            raise ParameterError(f"spheres: must be a list of three sphere indices [i, j, k] (the "
                                 f"bend is at j), got {show(v)}")
        if len(set(v)) != 3:
            raise ParameterError(f"spheres: a bend joins three different spheres, got {show(list(v))}")
        object.__setattr__(self, "spheres", tuple(int(k) for k in v))
        object.__setattr__(self, "stiffness", number(self.stiffness, "stiffness", minimum=0.0,
                                                      strict=True))

    def energy(self, x) -> float:
        """The bending energy of centres ``x`` (N, 3)."""
        i, j, k = self.spheres
        u, w = x[i] - x[j], x[k] - x[j]
        return self.stiffness * (1.0 + float(u @ w) / math.sqrt(float(u @ u) * float(w @ w)))

    def forces(self, x) -> np.ndarray:
        """The forces (N, 3) of the bend on the spheres (minus the gradient of its energy; zero
        on all but its three), at centres ``x`` (N, 3)."""
        i, j, k = self.spheres
        x = np.asarray(x, float)
        u, w = x[i] - x[j], x[k] - x[j]
        lu, lw = math.sqrt(float(u @ u)), math.sqrt(float(w @ w))
        eu, ew = u / lu, w / lw
        c = float(eu @ ew)
        gi = (ew - c * eu) / lu          # d(cos theta)/dx_i
        gk = (eu - c * ew) / lw          # d(cos theta)/dx_k
        f = np.zeros_like(x)
        f[i], f[k] = -self.stiffness * gi, -self.stiffness * gk
        f[j] = self.stiffness * (gi + gk)
        return f

    def as_dict(self) -> dict:
        return {"spheres": list(self.spheres), "stiffness": self.stiffness}


ArmSpec = Union[PrescribedArm, SpringArm, MuscleArm]
_ARM_CLASSES = {"prescribed": PrescribedArm, "spring": SpringArm, "muscle": MuscleArm}


@dataclass(frozen=True)
class SwimmerSpec:
    """A bead swimmer: spheres, arms, the mobility model, and a description.

    Two specs are equal when they describe the same swimmer (``description`` and ``name`` are
    not compared).

    Checked on construction: sphere indices in range, no arm given twice, every sphere joined
    to another by an arm (the connected groups are the file's swimmers, :attr:`groups`), no two
    spheres overlapping at t* = 0 and no arm whose rest state or stroke
    would make its spheres overlap, and each prescribed arm's length at t* = 0 equal (to
    :data:`LENGTH_TOLERANCE`) to the distance of its spheres.
    """

    spheres: tuple[SphereSpec, ...]
    arms: tuple[ArmSpec, ...]
    mobility: str = default("file", "mobility")
    description: str = field(default=default("file", "description"), compare=False)
    name: str | None = field(default=None, compare=False)
    bends: tuple[BendSpec, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "spheres", tuple(self.spheres))
        object.__setattr__(self, "arms", tuple(self.arms))
        object.__setattr__(self, "bends", tuple(self.bends))
        if self.mobility not in MOBILITIES:
            raise ParameterError(f"mobility: choose one of {', '.join(MOBILITIES)}, got "
                                 f"{show(self.mobility)}")
        if not isinstance(self.description, str):
            raise ParameterError(f"description: must be a string, got {show(self.description)}")
        n = len(self.spheres)
        if n < 2:
            raise ParameterError(f"spheres: a swimmer needs at least 2 spheres, got {n}")
        if not self.arms:
            raise ParameterError("arms: a swimmer needs at least one arm")
        x, a = self.positions, self.radii
        for i in range(n):
            for j in range(i):
                r = float(np.linalg.norm(x[i] - x[j]))
                if r <= a[i] + a[j]:
                    raise ParameterError(
                        f"spheres[{i}].position: overlaps spheres[{j}] at t* = 0 (centres {r:.6g} "
                        f"apart, radii sum {a[i] + a[j]:.6g}); move the spheres apart")
        joined: dict[frozenset, int] = {}
        for k, arm in enumerate(self.arms):
            where = f"arms[{k}]"
            for s in arm.spheres:
                if not 0 <= s < n:
                    raise ParameterError(f"{where}.spheres: sphere index {s} out of range (the "
                                         f"swimmer has {n} spheres, indices 0 to {n - 1})")
            key = frozenset(arm.spheres)
            if key in joined:
                raise ParameterError(f"{where}.spheres: spheres {list(arm.spheres)} are already "
                                     f"joined by arms[{joined[key]}]")
            joined[key] = k
            i, j = arm.spheres
            contact = a[i] + a[j]
            shortest = arm.rest - arm.amplitude if arm.kind == "prescribed" else arm.rest
            if shortest <= contact:
                what = "amplitude" if arm.kind == "prescribed" and arm.rest > contact else "rest"
                raise ParameterError(
                    f"{where}.{what}: the arm would be {shortest:.6g} long, not more than the radii "
                    f"sum {contact:.6g} of spheres {i} and {j}: they would overlap")
            if arm.kind == "prescribed":
                want = float(arm.length(0.0))
                have = float(np.linalg.norm(x[j] - x[i]))
                if abs(have - want) > LENGTH_TOLERANCE * want:
                    raise ParameterError(
                        f"{where}: spheres {i} and {j} are {have!r} apart at t* = 0, but the arm's "
                        f"length there is rest + amplitude cos(phase) = {want!r}; move the spheres "
                        "(full double precision) or change rest, amplitude or phase")
        # The arms join the spheres into connected groups: each is one swimmer (a file may hold
        # several, side by side); a sphere joined to nothing is no swimmer.
        alone = [g[0] for g in self.groups if len(g) == 1]
        if alone:
            raise ParameterError(f"arms: spheres {alone} are not joined to any other sphere by an "
                                 "arm (a swimmer is two or more spheres joined by arms); add an arm "
                                 "or remove them")
        group = {s: g for g, members in enumerate(self.groups) for s in members}
        for k, bend in enumerate(self.bends):
            if not all(0 <= s < n for s in bend.spheres):
                raise ParameterError(f"bends[{k}].spheres: a sphere index out of range (the "
                                     f"swimmer has {n} spheres, indices 0 to {n - 1})")
            if len({group[s] for s in bend.spheres}) != 1:
                raise ParameterError(f"bends[{k}].spheres: spheres {list(bend.spheres)} belong to "
                                     "different swimmers (no chain of arms joins them): a bend "
                                     "acts within one swimmer")

    # -- views ----------------------------------------------------------------------------------
    @property
    def groups(self) -> tuple[tuple[int, ...], ...]:
        """The swimmers of the file: the sets of spheres that chains of arms join (connected
        components), each sorted, ordered by their first sphere.  One group for a single
        swimmer; a file whose arms join its spheres into several groups holds several swimmers,
        which move each with its own rigid motion (and have no periodic orbit of one)."""
        n = len(self.spheres)
        parent = list(range(n))

        def root(i):
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for arm in self.arms:
            a, b = (root(s) for s in arm.spheres)
            if a != b:
                parent[max(a, b)] = min(a, b)
        out: dict[int, list[int]] = {}
        for i in range(n):
            out.setdefault(root(i), []).append(i)
        return tuple(tuple(g) for _, g in sorted(out.items()))

    def group_arms(self, group: int) -> tuple[int, ...]:
        """The arms of swimmer ``group`` (an index into :attr:`groups`)."""
        members = set(self.groups[group])
        return tuple(k for k, arm in enumerate(self.arms) if arm.spheres[0] in members)

    @property
    def positions(self) -> np.ndarray:
        """(N, 3) sphere centres at t* = 0."""
        return np.array([s.position for s in self.spheres], float)

    @property
    def radii(self) -> np.ndarray:
        return np.array([s.radius for s in self.spheres], float)

    @property
    def axis(self) -> int | None:
        """The coordinate axis (0, 1, 2) along which every sphere centre lies at t* = 0 (the
        other two coordinates the same for all, exactly), or None."""
        x = self.positions
        for k in range(3):
            others = [c for c in range(3) if c != k]
            if np.all(x[:, others] == x[0, others]):
                return k
        return None

    @property
    def collinear_x(self) -> bool:
        """On the x axis in free space: the swimmer keeps to its line and its displacement per
        period is ``delta_x`` along x (the paper's swimmers)."""
        return self.axis == 0 and self.mobility in FREE_SPACE_MOBILITIES

    @property
    def muscles(self) -> tuple[int, ...]:
        """Indices of the muscle arms."""
        return tuple(k for k, arm in enumerate(self.arms) if arm.kind == "muscle")

    @property
    def prescribed(self) -> tuple[int, ...]:
        return tuple(k for k, arm in enumerate(self.arms) if arm.kind == "prescribed")

    def with_mobility(self, mobility: str | None) -> "SwimmerSpec":
        """The same swimmer under another mobility model (None: unchanged)."""
        if mobility is None or mobility == self.mobility:
            return self
        return SwimmerSpec(self.spheres, self.arms, mobility, self.description, self.name, self.bends)

    def moved(self, rotation, translation=(0.0, 0.0, 0.0)) -> "SwimmerSpec":
        """The swimmer with every position mapped by ``x -> rotation @ x + translation``."""
        R = np.asarray(rotation, float)
        if R.shape != (3, 3) or not np.allclose(R.T @ R, np.eye(3), atol=1e-12) or np.linalg.det(R) < 0:
            raise ParameterError("moved: rotation must be a proper 3x3 rotation matrix")
        b = np.asarray(translation, float)
        spheres = tuple(SphereSpec(s.radius, tuple(R @ np.array(s.position) + b)) for s in self.spheres)
        return SwimmerSpec(spheres, self.arms, self.mobility, self.description, self.name, self.bends)

    def placed(self, height: float | None = None, tilt: float | None = None) -> "SwimmerSpec":
        """The swimmer moved rigidly so that its centroid is ``height`` above the plane z = 0
        (the wall of ``rpy-wall`` and ``oseen-wall``) and its principal axis makes the angle
        ``tilt`` (radians, :func:`axis_tilt`) with that plane; None keeps the file's.  The tilt
        turns the swimmer about the horizontal line through its centroid perpendicular to its
        axis (its heading along the wall is kept).  For one swimmer (a file with several is
        refused: place each by its positions); a spec with a sphere at or below the wall is
        still made (the model refuses it, naming the sphere)."""
        if len(self.groups) > 1:
            raise ParameterError(f"height, tilt: the file holds {len(self.groups)} swimmers; they "
                                 "place one swimmer (give the positions of each instead)")
        x = self.positions
        centre = x.mean(axis=0)
        R = np.eye(3)
        if tilt is not None:
            tilt = number(tilt, "tilt")
            if not abs(tilt) < math.pi / 2:
                raise ParameterError(f"tilt: must be between -pi/2 and pi/2 radians (the axis' "
                                     f"angle to the wall), got {tilt:g}")
            axis = _principal_axis(x)
            flat = math.hypot(axis[0], axis[1])
            if flat < 1e-9:
                raise ParameterError("tilt: the swimmer's axis is normal to the wall, so no "
                                     "heading along it says which way to tilt; turn it in the file")
            k = np.cross([axis[0] / flat, axis[1] / flat, 0.0], [0.0, 0.0, 1.0])
            delta = tilt - math.asin(max(-1.0, min(1.0, axis[2])))
            K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
            R = np.eye(3) + math.sin(delta) * K + (1.0 - math.cos(delta)) * K @ K   # Rodrigues
        z = centre[2] if height is None else number(height, "height", minimum=0.0, strict=True)
        return self.moved(R, np.array([centre[0], centre[1], z]) - R @ centre)

    def as_dict(self) -> dict:
        """The swimmer file (JSON-able), as :func:`swimmer_from_dict` reads it."""
        out = {"description": self.description, "mobility": self.mobility,
               "spheres": [s.as_dict() for s in self.spheres],
               "arms": [arm.as_dict() for arm in self.arms]}
        if self.bends:
            out["bends"] = [b.as_dict() for b in self.bends]
        if not self.description:
            del out["description"]
        return out


def _principal_axis(x: np.ndarray) -> np.ndarray:
    """The unit direction of the best-fit line of centres ``x`` (k, 3), oriented from the first
    centre towards the last."""
    axis = np.linalg.svd(x - x.mean(axis=0))[2][0]
    return -axis if axis @ (x[-1] - x[0]) < 0 else axis


def axis_tilt(x) -> float:
    """Angle (radians) of the best-fit line of centres ``x`` (k, 3) to the plane z = 0, positive
    where it rises from the first centre towards the last (a swimmer's tilt above the wall)."""
    axis = _principal_axis(np.asarray(x, float))
    return float(math.asin(max(-1.0, min(1.0, axis[2]))))


# -- reading -------------------------------------------------------------------------------------

def _arm_from_dict(data, k: int) -> ArmSpec:
    where = f"arms[{k}]"
    if not isinstance(data, dict):
        raise ParameterError(f"{where}: must be a JSON object, got {show(data)}")
    if "kind" not in data:
        raise ParameterError(f"{where}.kind: missing (one of {', '.join(ARM_KINDS)})")
    kind = data["kind"]
    if kind not in ARM_KINDS:
        raise ParameterError(f"{where}.kind: choose one of {', '.join(ARM_KINDS)}, got {show(kind)}")
    check_keys(data, where, kind)
    fields = {key: value for key, value in data.items() if key != "kind"}
    try:
        return _ARM_CLASSES[kind](**fields)
    except ParameterError as err:
        raise ParameterError(f"{where}.{err}") from None


def swimmer_from_dict(data, name: str | None = None) -> SwimmerSpec:
    """A :class:`SwimmerSpec` from the parsed JSON of a swimmer file (every field checked)."""
    check_keys(data, "", "file")
    spheres_data, arms_data = data["spheres"], data["arms"]
    if not isinstance(spheres_data, list):
        raise ParameterError(f"spheres: must be a list of spheres, got {show(spheres_data)}")
    if not isinstance(arms_data, list):
        raise ParameterError(f"arms: must be a list of arms, got {show(arms_data)}")
    spheres = []
    for k, s in enumerate(spheres_data):
        check_keys(s, f"spheres[{k}]", "sphere")
        try:
            spheres.append(SphereSpec(s["radius"], s["position"]))
        except ParameterError as err:
            raise ParameterError(f"spheres[{k}].{err}") from None
    arms = [_arm_from_dict(a, k) for k, a in enumerate(arms_data)]
    bends_data = data.get("bends", default("file", "bends"))
    if not isinstance(bends_data, list):
        raise ParameterError(f"bends: must be a list of bends, got {show(bends_data)}")
    bends = []
    for k, b in enumerate(bends_data):
        check_keys(b, f"bends[{k}]", "bend")
        try:
            bends.append(BendSpec(b["spheres"], b["stiffness"]))
        except ParameterError as err:
            raise ParameterError(f"bends[{k}].{err}") from None
    return SwimmerSpec(tuple(spheres), tuple(arms), data.get("mobility", default("file", "mobility")),
                       data.get("description", default("file", "description")), name, tuple(bends))


def example_names() -> tuple[str, ...]:
    """Names of the swimmer files shipped with the package (``--swimmer NAME``)."""
    folder = resources.files(_EXAMPLE_PACKAGE) / _EXAMPLE_FOLDER
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".json")))


def example_path(name: str):
    """The shipped file of example ``name``."""
    return resources.files(_EXAMPLE_PACKAGE) / _EXAMPLE_FOLDER / f"{name}.json"


def load_swimmer(name_or_path: str | Path) -> SwimmerSpec:
    """Read a swimmer file, or a shipped example by name (see :func:`example_names`); ``"-"``
    reads the file from standard input (a pipe or a device path is read like a file)."""
    from .files import read_json

    text = str(name_or_path)
    path = Path(name_or_path)
    if text == "-":
        source, name = "-", "stdin"
    elif os.path.exists(path) and not path.is_dir():
        source, name = path, path.stem
    elif text in example_names():
        source, name = example_path(text), text
    else:
        raise ParameterError(f"swimmer {text!r}: no such file and no such example "
                             f"(examples: {', '.join(example_names())})")
    data = read_json(source, "swimmer file")
    try:
        return swimmer_from_dict(data, name)
    except ParameterError as err:
        raise ParameterError(f"swimmer file {source}: {err}") from None


# -- the package's swimmers as files ---------------------------------------------------------------

def collinear_positions(lengths) -> list[list[float]]:
    """Positions along x of spheres joined in a chain by arms of ``lengths``, centroid at 0."""
    x = np.concatenate([[0.0], np.cumsum(np.asarray(lengths, float))])
    x -= x.mean()
    return [[float(v), 0.0, 0.0] for v in x]


def from_params(params, forcing, description: str = "", name: str | None = None) -> SwimmerSpec:
    """The paper's swimmer (:class:`~mjswim.params.Params`, :class:`~mjswim.forcing.Forcing`)
    as a bead swimmer: three spheres on the x axis at rest, arm 1 joining spheres 0 and 1."""
    arms = []
    for i in range(2):
        rest = params.lambdas[i]
        if i in params.muscle_arms:
            arms.append(MuscleArm((i, i + 1), rest, params.Js[i], params.Jp[i], params.K[i],
                                  forcing.arms[i]))
        else:
            arms.append(SpringArm((i, i + 1), rest, params.H))
    spheres = tuple(SphereSpec(params.alpha, p) for p in collinear_positions(params.lambdas))
    return SwimmerSpec(spheres, tuple(arms), "oseen", description, name)


def prescribed_three_sphere(alpha: float, lambda1: float, d, phi, description: str = "",
                            name: str | None = "prescribed") -> SwimmerSpec:
    """The Najafi-Golestanian swimmer (:class:`mjswim.models.stroke.Stroke`'s fields): three spheres of radius
    ``alpha``, arms ``L_i = lambda_i + d_i cos(t* + phi_i)``, positioned at t* = 0."""
    lambdas = (lambda1, 1.0 - lambda1)
    arms = tuple(PrescribedArm((i, i + 1), lambdas[i], d[i], phi[i]) for i in range(2))
    spheres = tuple(SphereSpec(alpha, p)
                    for p in collinear_positions([float(arm.length(0.0)) for arm in arms]))
    return SwimmerSpec(spheres, arms, "oseen", description, name)


__all__ = ["ARM_KINDS", "LENGTH_TOLERANCE", "SphereSpec", "PrescribedArm", "SpringArm", "MuscleArm",
           "ArmSpec", "BendSpec", "SwimmerSpec", "swimmer_from_dict", "load_swimmer", "example_names",
           "example_path", "from_params", "prescribed_three_sphere", "collinear_positions", "axis_tilt"]
