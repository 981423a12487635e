"""Parameters of the three-sphere swimmer with Hill-type arms.

Two parameter sets describe the same swimmer:

* :class:`Params`, the paper's dimensionless numbers (section "Non-dimensionalization"):
  ``Js_i = k_s,i / (omega B_i)``, ``Jp_i = k_p,i / (omega B_i)``, ``K_i = k_s,i / (mu omega l)``,
  ``H = h / (mu omega l)``, ``alpha = a / l``, ``lambda_i = l_i / l``;
* :class:`PhysicalParams`, the constants in SI units (mu, a, l1, l2, k_s, k_p, B per arm, h,
  omega and the amplitude of the active tension S).

Arms are numbered as in the paper: arm 1 joins spheres 1 and 2 (the tail arm), arm 2 joins
spheres 2 and 3.  In the ``muscle-spring`` variant arm 1 is the passive spring (constant H)
and arm 2 is the muscle.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from .errors import ParameterError

VARIANTS = ("two-muscle", "muscle-spring")


def _pair(value, name: str) -> tuple[float, float]:
    """Accept a scalar (same for both arms) or a pair; return a pair of floats."""
    if isinstance(value, (int, float)):
        return (float(value), float(value))
    try:
        first, second = value
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number or a pair (arm 1, arm 2), got {value!r}")
    return (float(first), float(second))


def _require_positive(name: str, value: float, hint: str = "") -> None:
    if not math.isfinite(value) or value <= 0.0:
        raise ParameterError(f"{name}={value!r} must be a positive finite number{hint}")


@dataclass(frozen=True)
class Params:
    """Dimensionless parameters of the swimmer (paper, eqs. ODEsystem1-ODEsystem5, tau1_elastic).

    ``Js``, ``Jp`` and ``K`` are pairs (arm 1, arm 2).  For the ``muscle-spring`` variant the
    entries for arm 1 are not used (arm 1 is the passive spring of constant ``H``); they are
    kept equal to arm 2's so that a parameter set prints the same way for both variants.
    """

    variant: str = "two-muscle"
    Js: tuple[float, float] = (4.0, 4.0)
    Jp: tuple[float, float] = (3.0, 3.0)
    K: tuple[float, float] = (2.0, 2.0)
    H: float | None = None
    alpha: float = 0.1
    lambda1: float = 0.5

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ParameterError(f"variant={self.variant!r}: choose one of {', '.join(VARIANTS)}")
        for name in ("Js", "Jp", "K"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))
        muscles = (2,) if self.variant == "muscle-spring" else (1, 2)
        for arm in muscles:
            for name in ("Js", "Jp", "K"):
                _require_positive(f"{name} (arm {arm})", getattr(self, name)[arm - 1])
        if self.variant == "muscle-spring":
            if self.H is None:
                raise ParameterError("the muscle-spring variant needs the passive spring constant H > 0")
            _require_positive("H", float(self.H), " (the passive spring constant h / (mu omega l))")
            object.__setattr__(self, "H", float(self.H))
        elif self.H is not None:
            object.__setattr__(self, "H", float(self.H))
        _require_positive("alpha", self.alpha, " (alpha = a / l, sphere radius over body length)")
        if not 0.0 < self.lambda1 < 1.0:
            raise ParameterError(
                f"lambda1={self.lambda1!r} must lie in (0, 1): it is the rest length of arm 1 over "
                "the body length, and lambda2 = 1 - lambda1")
        shortest = min(self.lambda1, self.lambda2)
        if 2.0 * self.alpha >= shortest:
            raise ParameterError(
                f"alpha={self.alpha!r} makes the spheres overlap at rest: the shorter arm has rest "
                f"length {shortest!r}, so need alpha < {shortest / 2!r}")

    @property
    def lambda2(self) -> float:
        """Rest length of arm 2 over the body length, ``1 - lambda1``."""
        return 1.0 - self.lambda1

    @property
    def lambdas(self) -> tuple[float, float]:
        return (self.lambda1, self.lambda2)

    @property
    def muscle_arms(self) -> tuple[int, ...]:
        """Zero-based indices of the arms that are muscles."""
        return (1,) if self.variant == "muscle-spring" else (0, 1)

    def at_frequency(self, omega: float) -> "Params":
        """The same physical swimmer actuated at ``omega`` times the reference frequency.

        Js, Jp, K and H are inversely proportional to omega (their definitions), alpha and
        lambda1 do not depend on it.  The reference is the frequency at which ``self`` holds.
        """
        _require_positive("omega", omega)
        scale = 1.0 / omega
        return dataclasses.replace(
            self,
            Js=tuple(v * scale for v in self.Js),
            Jp=tuple(v * scale for v in self.Jp),
            K=tuple(v * scale for v in self.K),
            H=None if self.H is None else self.H * scale,
        )

    def to_physical(self, *, mu: float = 1e-3, length: float = 1e-3, omega: float = 1.0,
                    eps: float = 0.0) -> "PhysicalParams":
        """Physical constants that give these dimensionless numbers (SI units).

        ``length`` is the body length l = l1 + l2, ``omega`` the actuation frequency in rad/s
        and ``eps`` the amplitude of sigma (so S has amplitude eps * mu * omega * l**2).
        """
        for name, value in (("mu", mu), ("length", length), ("omega", omega)):
            _require_positive(name, value)
        ks = tuple(K * mu * omega * length for K in self.K)
        B = tuple(k / (omega * Js) for k, Js in zip(ks, self.Js))
        kp = tuple(Jp * omega * b for Jp, b in zip(self.Jp, B))
        h = None if self.H is None else self.H * mu * omega * length
        return PhysicalParams(
            variant=self.variant, mu=mu, a=self.alpha * length, l1=self.lambda1 * length,
            l2=self.lambda2 * length, ks=ks, kp=kp, B=B, h=h, omega=omega,
            S_amplitude=eps * mu * omega * length**2)

    def as_dict(self) -> dict:
        return {"variant": self.variant, "Js": list(self.Js), "Jp": list(self.Jp),
                "K": list(self.K), "H": self.H, "alpha": self.alpha, "lambda1": self.lambda1}


@dataclass(frozen=True)
class PhysicalParams:
    """Physical constants of the swimmer in SI units.

    ``ks``, ``kp``, ``B`` are pairs (arm 1, arm 2) of the series spring stiffness (N/m), the
    parallel spring stiffness (N/m) and the dashpot constant (N s/m); ``h`` is the passive
    spring of the muscle-spring variant (N/m); ``S_amplitude`` is the amplitude of the active
    tension (N), so that sigma = S / (mu omega l^2) has amplitude eps.
    """

    variant: str = "two-muscle"
    mu: float = 1e-3
    a: float = 1e-4
    l1: float = 5e-4
    l2: float = 5e-4
    ks: tuple[float, float] = (2e-6, 2e-6)
    kp: tuple[float, float] = (1.5e-6, 1.5e-6)
    B: tuple[float, float] = (5e-7, 5e-7)
    h: float | None = None
    omega: float = 1.0
    S_amplitude: float = 0.0

    def __post_init__(self) -> None:
        if self.variant not in VARIANTS:
            raise ParameterError(f"variant={self.variant!r}: choose one of {', '.join(VARIANTS)}")
        for name in ("ks", "kp", "B"):
            object.__setattr__(self, name, _pair(getattr(self, name), name))
        for name in ("mu", "a", "l1", "l2", "omega"):
            _require_positive(name, getattr(self, name), " (SI units)")
        if not math.isfinite(self.S_amplitude) or self.S_amplitude < 0:
            raise ParameterError(f"S_amplitude={self.S_amplitude!r} must be >= 0 (newtons)")
        # Dimensionless validation (overlap, muscle constants) happens in to_dimensionless().
        self.to_dimensionless()

    @property
    def length(self) -> float:
        """Body length l = l1 + l2 (m)."""
        return self.l1 + self.l2

    def to_dimensionless(self) -> tuple[Params, float]:
        """The paper's dimensionless numbers and eps = S_amplitude / (mu omega l^2)."""
        l, w, mu = self.length, self.omega, self.mu
        muscles = (1,) if self.variant == "muscle-spring" else (0, 1)
        for arm in muscles:
            for name in ("ks", "kp", "B"):
                _require_positive(f"{name} (arm {arm + 1})", getattr(self, name)[arm], " (SI units)")
        if self.variant == "muscle-spring":
            if self.h is None:
                raise ParameterError("the muscle-spring variant needs the passive spring constant h > 0")
            _require_positive("h", self.h, " (N/m)")
        Js = tuple(k / (w * b) for k, b in zip(self.ks, self.B))
        Jp = tuple(k / (w * b) for k, b in zip(self.kp, self.B))
        K = tuple(k / (mu * w * l) for k in self.ks)
        H = None if self.h is None else self.h / (mu * w * l)
        params = Params(variant=self.variant, Js=Js, Jp=Jp, K=K, H=H,
                        alpha=self.a / l, lambda1=self.l1 / l)
        return params, self.S_amplitude / (mu * w * l**2)


def table1() -> Params:
    """The paper's Table 1 (two identical muscle arms, lambda1 = lambda2 = 1/2)."""
    return Params(variant="two-muscle", Js=4.0, Jp=3.0, K=2.0, H=None, alpha=0.1, lambda1=0.5)


def table2() -> Params:
    """The paper's Table 2 (passive spring H on arm 1, muscle on arm 2).  lambda1 = 1/2 is
    mjswim's assumption: the paper's Table 2 gives none (ERRATA.md entry 11)."""
    return Params(variant="muscle-spring", Js=4.0, Jp=3.0, K=2.0, H=5.0, alpha=0.1, lambda1=0.5)


#: The paper's epsilon for both tables.
TABLE_EPS = 0.7


def preset(variant: str) -> Params:
    """The table of the paper that goes with ``variant``."""
    if variant == "two-muscle":
        return table1()
    if variant == "muscle-spring":
        return table2()
    raise ParameterError(f"variant={variant!r}: choose one of {', '.join(VARIANTS)}")


OVERRIDABLE = ("Js", "Jp", "K", "H", "alpha", "lambda1")


def preset_with(variant: str, *, omega: float = 1.0, **overrides) -> Params:
    """The variant's table with PARAMS overridden, at ``omega`` times the reference frequency.

    ``overrides``: any of Js, Jp, K (a number: both muscle arms), H, alpha, lambda1; None keeps
    the table's value.  The one place a preset is modified (the command line and the sweep use it).
    """
    unknown = set(overrides) - set(OVERRIDABLE)
    if unknown:
        raise ParameterError(f"unknown parameter(s) {', '.join(sorted(unknown))}: choose from "
                             f"{', '.join(OVERRIDABLE)}")
    values = {k: v for k, v in overrides.items() if v is not None}
    if variant == "two-muscle" and "H" in values:
        raise ParameterError("--H is the passive spring of the muscle-spring variant; the two-muscle "
                             "swimmer has none (drop --H or use --variant muscle-spring)")
    fields = preset(variant).as_dict()
    for name, value in values.items():
        fields[name] = (value, value) if name in ("Js", "Jp", "K") else value
    return Params(**fields).at_frequency(omega)
