"""The one hydrodynamic force law, shared by the reduced models and the MuJoCo plugin.

N spheres of radii ``a_i`` at positions ``x_i`` (3D) in a fluid of viscosity ``mu``.  The
velocities ``v`` and the forces ``f`` the spheres exert on the fluid are related by ``v = M(x) f``
(paper, eqs. oseen1-oseen3, for three spheres on a line); the fluid exerts ``-f = -R(x) v`` on the
spheres with ``R = M^-1``.  ``M`` is made of 3x3 blocks: :func:`self_blocks` on the diagonal
(``I / (6 pi mu a_i)`` in free space) and, for a pair at separation ``r = x_j - x_i``,
:func:`pair_blocks`, in free space ``A(r) I + B(r) r r^T / r^2`` with

* ``oseen``: ``A = B = 1 / (8 pi mu r)``, the paper's (point forces);
* ``rpy``: Rotne-Prager-Yamakawa for unequal spheres (Zuk et al., J. Fluid Mech. 741, R5,
  2014), ``A = (1 + (a_i^2 + a_j^2) / (3 r^2)) / (8 pi mu r)``,
  ``B = (1 - (a_i^2 + a_j^2) / r^2) / (8 pi mu r)``, for separated spheres ``r > a_i + a_j``;
  positive definite for every such configuration;
* ``stokes``: no interaction; a swimmer then cannot translate (each sphere feels only its own
  Stokes drag, and the internal forces sum to zero).

Above a plane no-slip wall at z = 0 (fluid in z > 0, every centre higher than its radius), the
free-space blocks gain the wall's images (:func:`wall_image_blocks`) and the self blocks the
wall's near-field correction to (a/z)^5:

* ``rpy-wall``: the Rotne-Prager tensor above a wall (Swan & Brady, Phys. Fluids 19, 113306,
  2007, appendix), for unequal spheres by the same construction (Faxen's operators on Blake's
  tensor); symmetric and positive definite for separated spheres above the wall;
* ``oseen-wall``: Blake's image system for point forces (Proc. Camb. Phil. Soc. 70, 303, 1971)
  for the pairs, with the self blocks of ``rpy-wall``.

Far from the wall (heights ``z -> infinity`` at fixed separations) both tend to their free-space
models, the difference falling as 1/z.  The wall breaks the symmetry under rotations that do not
fix the z axis and under translations along it.

Along the line of centres the pair term is ``A + B``: ``1 / (4 pi mu r)`` for Oseen and
``(1 / (4 pi mu r)) (1 - (a_i^2 + a_j^2) / (3 r^2))`` for RPY.  The collinear three-sphere
functions below (:func:`mobility_matrix`, :func:`arm_mobility`, ...) are that axial projection
of the same pair coefficients, so the paper's reduced model, the general bead model and the
MuJoCo plugin (``mjswim/engine/native``, tested against :func:`mobility_3n`) share one force law;
they are free-space only and refuse a wall mobility.

Units are whatever the caller uses consistently; the dimensionless model uses ``mu = 1`` and
lengths in body lengths, so ``a = alpha``.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import HydroError
from .settings import FREE_SPACE_MOBILITIES as FREE_MOBILITIES, MOBILITIES, WALL_MOBILITIES

# f = E T: arm tensions (arm 1, arm 2) to forces the spheres exert on the fluid
# (eqs. balance1-balance3); the arm lengths change as L' = -E^T v (eqs. kine1-kine2).
E = np.array([[1.0, 0.0], [-1.0, 1.0], [0.0, -1.0]])



def check_mobility(model: str) -> str:
    if model not in MOBILITIES:
        raise HydroError(f"mobility={model!r}: choose one of {', '.join(MOBILITIES)}")
    return model


def pair_coefficients(r: float, ai: float, aj: float, mu: float, model: str) -> tuple[float, float, float, float]:
    """``(A, B, dA/dr, dB/dr)`` of the free-space pair block ``A I + B r r^T / r^2`` at distance
    ``r``, in 1 / (mu length) (and per length); ``r`` may be an array.  A wall mobility's block
    depends on more than ``r`` and is refused (see :func:`pair_blocks`)."""
    if model in WALL_MOBILITIES:
        raise HydroError(
            f"mobility={model!r} is a wall mobility: its pair blocks depend on the heights, not "
            "only on the distance, so the collinear three-sphere functions (pair_coefficients, "
            "mobility_matrix, arm_mobility, ...) do not apply; use mobility_3n with 3D positions, "
            f"or a free-space mobility ({', '.join(FREE_MOBILITIES)})")
    if model == "stokes":
        return 0.0, 0.0, 0.0, 0.0
    c = 1.0 / (8.0 * math.pi * mu)
    u = 1.0 / r                 # powers of 1/r by products: a pow of an array is slow
    if model == "oseen":
        A = c * u
        return A, A, -A * u, -A * u
    if model == "rpy":
        s = ai * ai + aj * aj
        u2 = u * u
        A = c * (u + s * u * u2 / 3.0)
        B = c * (u - s * u * u2)
        return A, B, c * (-u2 - s * u2 * u2), c * (-u2 + 3.0 * s * u2 * u2)
    raise HydroError(f"mobility={model!r}: choose one of {', '.join(MOBILITIES)}")


def pair_mobility(r: float, a: float, mu: float, model: str) -> tuple[float, float]:
    """Pair mobility along the line of centres, ``A + B``, at distance ``r`` and its derivative
    in ``r`` (equal spheres of radius ``a``)."""
    A, B, dA, dB = pair_coefficients(r, a, a, mu, model)
    return A + B, dA + dB


# -- N spheres in 3D -----------------------------------------------------------------------------

def _spheres(x, radii) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x, float)
    if x.ndim != 2 or x.shape[1] != 3 or len(x) < 1:
        raise HydroError(f"sphere positions must be an (N, 3) array, got shape {x.shape}")
    a = np.broadcast_to(np.asarray(radii, float), (len(x),)).copy()
    return x, a


def _check_wall(x: np.ndarray, a: np.ndarray) -> None:
    """Raise :class:`HydroError` for the first sphere whose centre is not above its radius."""
    low = x[:, 2] <= a
    if np.any(low):
        k = int(np.argmax(low))
        more = int(low.sum()) - 1
        raise HydroError(
            f"sphere {k} is not above the wall: its centre is at height z = {x[k, 2]:.6g}, not "
            f"more than its radius {a[k]:.6g} from the wall z = 0"
            + (f" (and {more} more sphere{'s' if more > 1 else ''})" if more else "")
            + "; the fluid fills z > 0: move the spheres up, or use a free-space mobility "
            f"({', '.join(FREE_MOBILITIES)})")


def check_spheres(x, radii, model: str | None = None) -> None:
    """Raise :class:`HydroError` for non-finite positions, non-positive radii, or two spheres
    that overlap (``|x_j - x_i| <= a_i + a_j``; the mobility relations need separated spheres);
    for a wall ``model`` (:data:`WALL_MOBILITIES`), also for a sphere that touches or crosses the
    wall (``z_i <= a_i``)."""
    x, a = _spheres(x, radii)
    if not np.all(np.isfinite(x)):
        raise HydroError("a sphere position is not finite: the integration diverged")
    if not np.all(np.isfinite(a) & (a > 0)):
        raise HydroError(f"sphere radii must be positive and finite, got {a.tolist()}")
    i, j = np.triu_indices(len(x), 1)           # the pairs in the order (0, 1), (0, 2), ..., (1, 2)
    r = _norm(x[j] - x[i])
    overlap = r <= a[i] + a[j]
    if np.any(overlap):
        k = int(np.argmax(overlap))                 # the first pair, as a loop would find it
        p, q = int(i[k]), int(j[k])
        raise HydroError(
            f"spheres {p} and {q} overlap: their centres are {float(r[k]):.6g} apart, less than the "
            f"sum of their radii {a[p] + a[q]:.6g}. The mobility relations hold only for "
            "separated spheres; reduce the stroke or forcing amplitude, or the radii")
    if model is not None and check_mobility(model) in WALL_MOBILITIES:
        _check_wall(x, a)


def _norm(d):
    """``|d|`` over the last axis as ``sqrt(d . d)``: analytic, so a complex step passes through."""
    return np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])


def _tensor(cI, cRR, R, cRz=None, czR=None, czz=None) -> np.ndarray:
    """``cI I + cRR R R^T + cRz R e_z^T + czR e_z R^T + czz e_z e_z^T`` (..., 3, 3) for vectors
    ``R`` (..., 3) and coefficients (...) (None: no such term), keeping a complex step.

    Built as one outer product and three strided updates: a dozen array operations whatever
    the size, where the cost of a bead model's field is the number of operations on small
    arrays (3 pairs of 3 spheres), not their size.  Each entry is summed in the order
    ``cRR R_p R_q + cI + cRz R_p + czR R_q + czz``, as an entry-by-entry loop would."""
    R = np.asarray(R)
    out = np.asarray(cRR)[..., None, None] * (R[..., :, None] * R[..., None, :])
    diag = out.reshape(out.shape[:-2] + (9,))[..., ::4]      # a view of the diagonal
    diag += np.asarray(cI)[..., None]
    if cRz is not None:
        out[..., :, 2] += np.asarray(cRz)[..., None] * R
    if czR is not None:
        out[..., 2, :] += np.asarray(czR)[..., None] * R
    if czz is not None:
        out[..., 2, 2] += czz
    return out


_EYE = np.eye(3)
_MIRROR = np.array([1.0, 1.0, -1.0])    # x -> its mirror image in the wall z = 0
_FREE_PART = {"oseen": "oseen", "rpy": "rpy", "stokes": "stokes",
              "rpy-wall": "rpy", "oseen-wall": "oseen"}


def pair_blocks(xi, xj, ai, aj, mu: float, model: str) -> np.ndarray:
    """Pair blocks ``M_ij`` (..., 3, 3) of the mobility, in 1 / (mu length): the velocity of
    sphere i (centre ``xi``, radius ``ai``) per unit force that sphere j (``xj``, ``aj``) exerts on
    the fluid, for many pairs at once (``xi``, ``xj``: (..., 3); ``ai``, ``aj``: (...) or numbers);
    ``xi != xj``.

    Free space: ``A I + B d d^T / r^2`` with ``d = xj - xi`` and ``(A, B)`` of
    :func:`pair_coefficients`.  Wall mobilities: the free-space block of the same model (``rpy``
    for ``rpy-wall``, ``oseen`` for ``oseen-wall``) plus the wall's images,
    :func:`wall_image_blocks`.  ``M_ji = M_ij^T`` (Lorentz reciprocity).

    Checks nothing (:func:`check_spheres` does); analytic in the positions, so complex-step
    derivatives pass through.
    """
    check_mobility(model)
    xi, xj = np.asarray(xi), np.asarray(xj)
    d = xj - xi
    free = _FREE_PART[model]
    if free == "stokes":
        return np.zeros(d.shape + (3,), dtype=np.result_type(d, float))
    r2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2]
    A, B, _, _ = pair_coefficients(np.sqrt(r2), np.asarray(ai), np.asarray(aj), mu, free)
    block = _tensor(A, B / r2, d)
    if model in WALL_MOBILITIES:
        block = block + wall_image_blocks(xi, xj, ai, aj, mu, model)
    return block


def wall_image_blocks(xi, xj, ai, aj, mu: float, model: str) -> np.ndarray:
    """The wall's part (..., 3, 3) of the pair block ``M_ij``, in 1 / (mu length): what a plane
    no-slip wall at z = 0 adds to the free-space block (both centres in z > 0).  Finite when
    ``xi = xj``; it is zero for a free-space ``model``.

    ``oseen-wall``: the image system of a point force above a no-slip plane (Blake, Proc. Camb.
    Phil. Soc. 70, 303, 1971): an opposite Stokeslet at the mirror image ``xj*`` of ``xj``, and
    there a Stokes doublet and a source dipole, their strengths ~ ``h`` and ``h^2`` (``h = z_j``).
    With ``R = xi - xj*``, ``s = |R|``, ``R3 = z_i + z_j``, ``t = z_i``, and ``i`` the velocity
    component, ``k`` the force component, ``8 pi mu`` times the block is

        (-1/s - 2 h t/s^3) delta_ik + (-1/s^3 + 6 h t/s^5) R_i R_k
        + (2 h/s^3 - 12 h t R3/s^5) R_i delta_k3 + (2 h/s^3) delta_i3 R_k - (4 h^2/s^3) delta_i3 delta_k3.

    ``rpy-wall``: the Rotne-Prager tensor above a wall of Swan & Brady (Phys. Fluids 19, 113306,
    2007, appendix), written as Faxen's operators ``(1 + a_i^2/6 lap_i)(1 + a_j^2/6 lap_j)``
    applied to Blake's tensor (``lap_i`` acting on the position of sphere i, ``lap_j`` on that
    of sphere j): for ``a_i = a_j`` that is their expression term by term.  It is the average of
    Blake's tensor over the surfaces of both spheres, exactly (a Stokes flow is biharmonic, and
    the image singularities lie below the wall, outside both spheres), so the mobility stays
    symmetric and positive definite for separated spheres above the wall, whatever their radii:
    the same construction gives the RPY tensor of unequal spheres in free space (Zuk et al. 2014),
    and it is how this function extends Swan & Brady's equal spheres to unequal ones.  With
    ``alpha = a_i^2/6``, ``beta = a_j^2/6`` it adds to the five coefficients above (derived with a
    computer-algebra system from Blake's tensor)::

        delta_ik:      alpha (-2/s^3 + 12 h R3/s^5) + beta (-2/s^3 + 12 t R3/s^5)
                       + alpha beta (24/s^5 - 120 R3^2/s^7)
        R_i R_k:       alpha (6/s^5 - 60 h R3/s^7) + beta (6/s^5 - 60 t R3/s^7)
                       + alpha beta (-120/s^7 + 840 R3^2/s^9)
        R_i delta_k3:  alpha (-12 h/s^5 + 120 h R3^2/s^7) + beta (-(24 t + 12 h)/s^5 + 120 t R3^2/s^7)
                       + alpha beta (480 R3/s^7 - 1680 R3^3/s^9)
        delta_i3 R_k:  alpha (12 h/s^5) - beta (12 h/s^5) - alpha beta (240 R3/s^7)
        delta_i3 delta_k3: -alpha (48 h R3/s^5) + beta (24 R3 (h - t)/s^5)
                       + alpha beta (-96/s^5 + 720 R3^2/s^7)

    At ``xi = xj`` (``R = (0, 0, 2h)``) the ``rpy-wall`` image is the wall's part of
    :func:`self_blocks`.
    """
    check_mobility(model)
    xi, xj = np.asarray(xi), np.asarray(xj)
    if model not in WALL_MOBILITIES:
        return np.zeros(np.broadcast_shapes(xi.shape, xj.shape) + (3,),
                        dtype=np.result_type(xi, xj, float))
    R = xi - xj * _MIRROR
    t, h = xi[..., 2], xj[..., 2]
    c = 1.0 / (8.0 * math.pi * mu)
    if R.dtype == float and R.size <= 3 * SMALL_BATCH:
        # A few pairs (a bead model's field at one time point): the same coefficients on
        # Python floats, pair by pair, cost some 100 float operations a pair where the array
        # path costs some 100 array operations whatever the size (each ~1 us on small arrays).
        # Both evaluate _image_coefficients' expressions in IEEE double: the same numbers.
        shape = R.shape[:-1]
        V = np.empty(shape + (7,))
        V[..., :3] = R
        V[..., 3], V[..., 4], V[..., 5], V[..., 6] = t, h, ai, aj
        C = c * np.array([_image_coefficients(ti, hi, 1.0 / math.sqrt(r0 * r0 + r1 * r1 + r2 * r2),
                                              a_i, a_j, model)
                          for r0, r1, r2, ti, hi, a_i, a_j in V.reshape(-1, 7).tolist()]
                         ).reshape(shape + (5,))
        return _tensor(C[..., 0], C[..., 1], R, C[..., 2], C[..., 3], C[..., 4])
    cI, cRR, cRe, ceR, cee = _image_coefficients(t, h, 1.0 / _norm(R), np.asarray(ai),
                                                 np.asarray(aj), model)
    return _tensor(c * cI, c * cRR, R, c * cRe, c * ceR, c * cee)


#: At most this many pairs, :func:`wall_image_blocks` evaluates its coefficients on Python floats
#: (the same expressions, :func:`_image_coefficients`); above it, on arrays.
SMALL_BATCH = 16


def _image_coefficients(t, h, u1, ai, aj, model: str):
    """The five coefficients of :func:`wall_image_blocks` times ``8 pi mu`` (``cI``, ``cRR``,
    ``cRe``, ``ceR``, ``cee``, its docstring's) from ``t = z_i``, ``h = z_j``, ``u1 = 1/|R|`` and
    the radii: arrays or Python floats alike (operators only)."""
    R3 = t + h
    u2 = u1 * u1
    u3 = u1 * u2
    u5 = u3 * u2
    # Blake's point-force image
    cI = -u1 - 2.0 * h * t * u3
    cRR = -u3 + 6.0 * h * t * u5
    cRe = 2.0 * h * u3 - 12.0 * h * t * R3 * u5
    ceR = 2.0 * h * u3
    cee = -4.0 * h * h * u3
    if model == "rpy-wall":
        # Faxen's Laplacians: alpha on the receiving sphere i, beta on the forcing sphere j
        al, be = ai * ai / 6.0, aj * aj / 6.0
        ab = al * be
        u7 = u5 * u2
        u9 = u7 * u2
        R3s = R3 * R3
        cI = cI + al * (-2.0 * u3 + 12.0 * h * R3 * u5) + be * (-2.0 * u3 + 12.0 * t * R3 * u5) \
            + ab * (24.0 * u5 - 120.0 * R3s * u7)
        cRR = cRR + al * (6.0 * u5 - 60.0 * h * R3 * u7) + be * (6.0 * u5 - 60.0 * t * R3 * u7) \
            + ab * (-120.0 * u7 + 840.0 * R3s * u9)
        cRe = cRe + al * (-12.0 * h * u5 + 120.0 * h * R3s * u7) \
            + be * (-(24.0 * t + 12.0 * h) * u5 + 120.0 * t * R3s * u7) \
            + ab * (480.0 * R3 * u7 - 1680.0 * R3s * R3 * u9)
        ceR = ceR + (al - be) * 12.0 * h * u5 - ab * 240.0 * R3 * u7
        cee = cee - al * 48.0 * h * R3 * u5 + be * 24.0 * R3 * (h - t) * u5 \
            + ab * (-96.0 * u5 + 720.0 * R3s * u7)
    return cI, cRR, cRe, ceR, cee


def self_blocks(x, radii, mu: float, model: str) -> np.ndarray:
    """Self blocks ``M_ii`` (N, 3, 3) in 1 / (mu length) of spheres at ``x`` (N, 3).

    Free space: Stokes' ``I / (6 pi mu a_i)``.  Wall mobilities (both): Swan & Brady's
    self-mobility above a no-slip wall (Phys. Fluids 19, 113306, 2007, appendix), with
    ``q = a_i / z_i``,

        (1 / (6 pi mu a_i)) [(1 - 9/16 q + 1/8 q^3 - 1/16 q^5) (I - e_z e_z^T)
                             + (1 - 9/8 q + 1/2 q^3 - 1/8 q^5) e_z e_z^T],

    Faxen's operators applied to Blake's image of the sphere's own force (the ``rpy-wall``
    :func:`wall_image_blocks` at ``xi = xj``).  It agrees with the exact series of a sphere near
    a wall (Faxen; Brenner 1961) to (a/z)^3, falls monotonically with the height and stays
    positive down to contact (``z = a``: 1/2 and 1/4 of Stokes' mobility).  Checks nothing;
    analytic in ``x``.
    """
    check_mobility(model)
    x = np.asarray(x)
    a = np.asarray(radii)
    c = 1.0 / (6.0 * math.pi * mu * a)          # (N,) or a number: it broadcasts against x
    if model not in WALL_MOBILITIES:
        return np.broadcast_to(c[..., None, None] * _EYE, x.shape + (3,)).copy()
    q = a / x[..., 2]
    q3 = q * q * q
    par = 1.0 - 9.0 / 16.0 * q + q3 / 8.0 - q3 * q * q / 16.0
    perp = 1.0 - 9.0 / 8.0 * q + q3 / 2.0 - q3 * q * q / 8.0
    # the diagonal written in place (a few operations on small arrays: their count is the cost)
    out = np.zeros(x.shape + (3,), dtype=np.result_type(x, c))
    out[..., 0, 0] = c * par
    out[..., 1, 1] = out[..., 0, 0]
    out[..., 2, 2] = c * perp
    return out


def mobility_3n(x, radii, mu: float, model: str) -> np.ndarray:
    """The (3N, 3N) mobility with ``v = M f`` (sphere i's velocity in rows 3i..3i+2), in
    1 / (mu length): :func:`self_blocks` on the diagonal, :func:`pair_blocks` ``M_ij`` above it
    and their transposes below.  Wall mobilities refuse a sphere that is not above the wall
    (:class:`HydroError`); overlap is checked by :func:`check_spheres`, not here."""
    check_mobility(model)
    x, a = _spheres(x, radii)
    if model in WALL_MOBILITIES:
        _check_wall(x, a)
    n = len(x)
    M = np.zeros((n, 3, n, 3))
    k = np.arange(n)
    M[k, :, k, :] = self_blocks(x, a, mu, model)
    i, j = np.triu_indices(n, 1)
    blocks = pair_blocks(x[i], x[j], a[i], a[j], mu, model)
    M[i, :, j, :] = blocks
    M[j, :, i, :] = np.swapaxes(blocks, -1, -2)
    return M.reshape(3 * n, 3 * n)


def velocity_jacobian(x, radii, f, mu: float, model: str) -> np.ndarray:
    """``J = d(M(x) f)/dx`` (3N, 3N) at fixed forces ``f`` (N, 3), in 1 / (mu length^2) times
    force: ``J[3i + p, 3k + q]`` is the change of sphere i's velocity component p per unit move
    of sphere k along axis q (the mobility's part of the Jacobian of a bead model's field
    ``v = M(x) B(x) T``).

    O(N^2): each pair block depends on its two spheres only, and a wall self block on its sphere's
    height, so complex steps of :func:`pair_blocks` over all pairs at once give every derivative,
    ``dM/dx = Im M(x + i h e) / h``, exact to round-off for ``h = 1e-20 a_min`` (Squire &
    Trefethen, SIAM Rev. 40, 110, 1998: there is no difference to cancel).  Three steps move
    sphere i of every pair along each axis; moving sphere j is the opposite wherever the law is
    invariant under translations (every axis in free space, x and y above a wall), so a wall
    mobility needs one more step (sphere j along z) and three of :func:`self_blocks`.
    """
    check_mobility(model)
    x, a = _spheres(x, radii)
    n = len(x)
    f = np.asarray(f, float)
    if f.shape != (n, 3):
        raise HydroError(f"forces must be an ({n}, 3) array like the positions, got shape {f.shape}")
    wall = model in WALL_MOBILITIES
    if wall:
        _check_wall(x, a)
    J = np.zeros((n, 3, n, 3))
    if model == "stokes":
        return J.reshape(3 * n, 3 * n)
    step = 1e-20 * float(a.min())
    i, j = np.triu_indices(n, 1)
    k = np.arange(n)
    xi, xj, fi, fj = x[i], x[j], f[i], f[j]

    def by_sphere(index, vals):         # sum the rows of vals (P, 3) that belong to each sphere
        return np.stack([np.bincount(index, vals[:, p], n) for p in range(3)], axis=1)

    for q in range(3):
        e = 1j * step * _EYE[q]
        dMi = pair_blocks(xi + e, xj, a[i], a[j], mu, model).imag / step    # dM_ij / dx_i,q
        if wall and q == 2:
            dMj = pair_blocks(xi, xj + e, a[i], a[j], mu, model).imag / step
        else:
            dMj = -dMi
        Jq = J[:, :, :, q]                                                   # a view of J
        # v_i gets M_ij f_j, v_j gets M_ji f_i = M_ij^T f_i
        Jq[i, :, j] = np.einsum("pab,pb->pa", dMj, fj)
        Jq[j, :, i] = np.einsum("pba,pb->pa", dMi, fi)
        diag = by_sphere(i, np.einsum("pab,pb->pa", dMi, fj)) + \
            by_sphere(j, np.einsum("pba,pb->pa", dMj, fi))
        if wall:
            diag = diag + np.einsum("pab,pb->pa", self_blocks(x + e, a, mu, model).imag / step, f)
        Jq[k, :, k] += diag
    return J.reshape(3 * n, 3 * n)


def mobility_cholesky(x, radii, mu: float, model: str) -> np.ndarray:
    """Lower Cholesky factor of :func:`mobility_3n`; checks overlap and definiteness."""
    check_spheres(x, radii, model)
    M = mobility_3n(x, radii, mu, model)
    try:
        return np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        lam = float(np.linalg.eigvalsh(M)[0])
        raise HydroError(
            f"the {model} mobility matrix of these {len(M) // 3} spheres is not positive definite "
            f"(smallest eigenvalue {lam:.3g}): the spheres are too close for this mobility model; "
            "reduce the amplitude or the radii, or use --mobility "
            f"{'rpy-wall' if model in WALL_MOBILITIES else 'rpy'}") from None


def resistance_3n(x, radii, mu: float, model: str) -> np.ndarray:
    """``R = M^-1`` (3N, 3N): the fluid exerts ``-R v`` on the spheres."""
    L = mobility_cholesky(x, radii, mu, model)
    inv = np.linalg.inv(L)
    return inv.T @ inv


def drag_forces(x, radii, v, mu: float, model: str) -> np.ndarray:
    """Forces (N, 3) the fluid exerts on spheres moving with velocities ``v`` (N, 3): ``-R v``.

    This is the force the MuJoCo plugin applies (less the part carried as joint damping); it
    solves ``M y = v`` by Cholesky, as the plugin does each step.
    """
    L = mobility_cholesky(x, radii, mu, model)
    v = np.asarray(v, float).reshape(-1)
    y = np.linalg.solve(L.T, np.linalg.solve(L, v))
    return -y.reshape(-1, 3)


def line_drag_forces(xl, radii, vl, mu: float, model: str) -> np.ndarray:
    """Forces the fluid exerts on spheres on one line moving along it: ``-R v`` along the line
    (free space only), for samples at once: positions ``xl`` and velocities ``vl`` along the line
    (..., N), radii (N,).  The along-line block of :func:`mobility_3n` (self terms
    ``1/(6 pi mu a_i)``, pair terms ``A + B``), solved by Cholesky: the force of
    :func:`drag_forces` for such spheres, at the cost of an N x N system (the plugin's collinear
    path).  Overlap is the caller's to check (:func:`check_spheres`)."""
    xl, vl = np.asarray(xl, float), np.asarray(vl, float)
    a = np.broadcast_to(np.asarray(radii, float), xl.shape[-1:])
    n = xl.shape[-1]
    if xl.ndim == 1 and n <= SMALL_LINE:
        return _line_drag_one(xl, a, vl, mu, model)
    d = xl[..., None, :] - xl[..., :, None]
    off = ~np.eye(n, dtype=bool)
    r = np.where(off, np.abs(d), 1.0)
    A, B, _, _ = pair_coefficients(r, a[:, None], a[None, :], mu, model)
    M = np.where(off, np.broadcast_to(np.asarray(A + B, float), r.shape), 0.0)
    M = M + np.diag(1.0 / (6.0 * math.pi * mu * a))
    try:
        Lc = np.linalg.cholesky(M)
    except np.linalg.LinAlgError:
        raise _line_indefinite(model, n) from None
    y = np.linalg.solve(np.swapaxes(Lc, -1, -2), np.linalg.solve(Lc, vl[..., None]))[..., 0]
    return -y


def _line_indefinite(model: str, n: int) -> HydroError:
    """The refusal of :func:`line_drag_forces` where the along-line mobility is indefinite."""
    return HydroError(f"the {model} mobility of these {n} spheres on a line is not positive "
                      "definite: they are too close for this mobility model; reduce the "
                      "amplitude or the radii, or use mobility rpy")


#: Up to this many spheres, one state's along-line system is built, factorised and solved on
#: Python floats (:func:`_line_drag_one`): the Python force path's step on the paper's three
#: spheres, where the array version's cost is the count of its operations, not their size
#: (measured at N = 3: 140 us a call for the arrays, 15 us on floats).
SMALL_LINE = 8


def _line_drag_one(xl: np.ndarray, a: np.ndarray, vl: np.ndarray, mu: float, model: str):
    """:func:`line_drag_forces` of one state of a few spheres: the same matrix entry by entry,
    factorised (Cholesky, refusing a pivot that is not positive, as LAPACK does) and solved on
    Python floats."""
    n = len(xl)
    x, r_, v = xl.tolist(), a.tolist(), vl.tolist()
    M = [[0.0] * n for _ in range(n)]
    for i in range(n):
        M[i][i] = 1.0 / (6.0 * math.pi * mu * r_[i])
        for j in range(i + 1, n):
            A, B, _, _ = pair_coefficients(abs(x[j] - x[i]), r_[i], r_[j], mu, model)
            M[i][j] = M[j][i] = A + B
    L = [[0.0] * n for _ in range(n)]
    for j in range(n):
        pivot = M[j][j] - sum(L[j][k] * L[j][k] for k in range(j))
        if not pivot > 0.0:
            raise _line_indefinite(model, n)
        L[j][j] = math.sqrt(pivot)
        for i in range(j + 1, n):
            L[i][j] = (M[i][j] - sum(L[i][k] * L[j][k] for k in range(j))) / L[j][j]
    z = [0.0] * n
    for i in range(n):                                  # L z = v
        z[i] = (v[i] - sum(L[i][k] * z[k] for k in range(i))) / L[i][i]
    y = [0.0] * n
    for i in reversed(range(n)):                        # L^T y = z
        y[i] = (z[i] - sum(L[k][i] * y[k] for k in range(i + 1, n))) / L[i][i]
    return -np.array(y)


# -- three spheres on a line (the paper's swimmer) ------------------------------------------------

def check_geometry(L1: float, L2: float, a: float) -> None:
    """Raise :class:`HydroError` if two spheres overlap (an arm shorter than 2a)."""
    for i, L in enumerate((L1, L2), start=1):
        if not math.isfinite(L):
            raise HydroError(f"arm {i} length is {L}: the integration diverged")
        if L < 2.0 * a:
            raise HydroError(
                f"spheres overlap: arm {i} has length {L:.6g} < 2a = {2 * a:.6g}. The mobility "
                "relations hold only for separated spheres; reduce the forcing amplitude eps or "
                "the radius alpha")


def mobility_matrix(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """The 3x3 mobility ``M`` with ``v = M f`` for arm lengths L1, L2 (eqs. oseen1-oseen3): the
    axial block of :func:`mobility_3n` for three equal spheres on a line."""
    self_term = 1.0 / (6.0 * math.pi * mu * a)
    m12, _ = pair_mobility(L1, a, mu, model)
    m23, _ = pair_mobility(L2, a, mu, model)
    m13, _ = pair_mobility(L1 + L2, a, mu, model)
    return np.array([[self_term, m12, m13], [m12, self_term, m23], [m13, m23, self_term]])


def mobility_derivatives(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """``dM/dL1`` and ``dM/dL2``, shape (2, 3, 3)."""
    _, d12 = pair_mobility(L1, a, mu, model)
    _, d23 = pair_mobility(L2, a, mu, model)
    _, d13 = pair_mobility(L1 + L2, a, mu, model)
    dM = np.zeros((2, 3, 3))
    dM[0, 0, 1] = dM[0, 1, 0] = d12
    dM[1, 1, 2] = dM[1, 2, 1] = d23
    dM[:, 0, 2] = dM[:, 2, 0] = d13
    return dM


def resistance_matrix(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """``R = M^-1``: the fluid exerts ``-R v`` on the spheres.  Checks overlap and definiteness."""
    check_geometry(L1, L2, a)
    M = mobility_matrix(L1, L2, a, mu, model)
    eig = np.linalg.eigvalsh(M)
    if eig[0] <= 0.0:
        raise HydroError(
            f"the {model} mobility matrix is not positive definite at L1={L1:.6g}, L2={L2:.6g} "
            f"(a={a:.6g}; smallest eigenvalue {eig[0]:.3g}): the spheres are too close for this "
            "mobility model; use a smaller eps or alpha, or --mobility rpy")
    return np.linalg.inv(M)


def arm_block(rows, mean: bool = True):
    """``-E^T (M E)`` of a symmetric 3x3 matrix ``M`` given by its rows (each three numbers or
    arrays of one shape), as a 2x2 nested list, and ``1^T M E / 3`` (None unless ``mean``).
    E's entries are 0 and +-1, so each product is exact and these differences are the matrix
    products to the last bit (without building the matrices: the reduced model asks at one
    point at a time, where an array product costs more than its arithmetic)."""
    me = [(r[0] - r[1], r[1] - r[2]) for r in rows]                       # M E, row by row
    block = [[-(me[0][k] - me[1][k]) for k in range(2)], [-(me[1][k] - me[2][k]) for k in range(2)]]
    return block, ([((me[0][k] + me[1][k]) + me[2][k]) / 3.0 for k in range(2)] if mean else None)


def arm_mobility(L1: float, L2: float, a: float, mu: float, model: str) -> tuple[np.ndarray, np.ndarray]:
    """``G`` (2x2) and ``w`` (2,) with ``L' = G T`` and ``x' = w . T`` for arm tensions ``T``.

    ``x`` is the mean of the three sphere positions.  For ``oseen`` ``G`` is eqs. ODE1-ODE2;
    ``w`` is the exact Oseen mean velocity (not the paper's small-radius formula V_0).  The
    products ``-E^T M E`` and ``1^T M E / 3`` of :func:`mobility_matrix` (:func:`arm_block`).
    """
    s = 1.0 / (6.0 * math.pi * mu * a)
    m12, _ = pair_mobility(L1, a, mu, model)
    m23, _ = pair_mobility(L2, a, mu, model)
    m13, _ = pair_mobility(L1 + L2, a, mu, model)
    G, w = arm_block([(s, m12, m13), (m12, s, m23), (m13, m23, s)])
    return np.array(G), np.array(w)


def arm_mobility_derivatives(L1: float, L2: float, a: float, mu: float,
                             model: str) -> tuple[np.ndarray, np.ndarray]:
    """``dG/dL_k`` (2, 2, 2) and ``dw/dL_k`` (2, 2), index k first."""
    dM = mobility_derivatives(L1, L2, a, mu, model)
    dME = dM @ E
    return -np.einsum("ji,kjl->kil", E, dME), dME.sum(axis=1) / 3.0


def paper_velocity_coefficients(L1: float, L2: float, a: float) -> np.ndarray:
    """``c`` with ``x' = c . L'``: the paper's leading-order-in-a/L velocity, eq. V_0 (ODEsystem3)."""
    s = L1 + L2
    return (a / 6.0) * np.array([-1.0 / s + 2.0 / L2 - 1.0 / L1, 1.0 / s - 2.0 / L1 + 1.0 / L2])


def paper_velocity_coefficient_derivatives(L1: float, L2: float, a: float) -> np.ndarray:
    """``dc/dL_k``, shape (2 [k], 2 [component])."""
    s2 = (L1 + L2) ** 2
    return (a / 6.0) * np.array([
        [1.0 / s2 + 1.0 / L1**2, -1.0 / s2 + 2.0 / L1**2],
        [1.0 / s2 - 2.0 / L2**2, -1.0 / s2 - 1.0 / L2**2],
    ])


def mean_velocity_one_form(L1: float, L2: float, a: float, mu: float, model: str) -> np.ndarray:
    """``c`` with ``x' = c . L'`` for the exact mean velocity of the mobility model: ``w G^-1``."""
    G, w = arm_mobility(L1, L2, a, mu, model)
    return np.linalg.solve(G.T, w)
