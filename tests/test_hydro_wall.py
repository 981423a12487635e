"""The wall mobilities (``rpy-wall``, ``oseen-wall``): a plane no-slip wall at z = 0, fluid in z > 0."""

import math

import numpy as np
import pytest

from conftest import fitted_order
from mjswim import hydro

WALL = hydro.WALL_MOBILITIES
FREE_OF = {"rpy-wall": "rpy", "oseen-wall": "oseen"}


def spheres_above_wall(rng, n, radii, span=1.5, height=2.0, first=None):
    """``n`` separated spheres (centres in a box of side ``span``, heights up to ``height``), each
    centre above its radius: placed one by one after the centres ``first`` (if given), a draw that
    overlaps an earlier sphere or the wall is drawn again."""
    radii = np.broadcast_to(radii, (n,))
    x = np.zeros((0, 3)) if first is None else np.atleast_2d(first)
    while len(x) < n:
        a = radii[len(x)]
        p = np.array([*rng.uniform(-span / 2, span / 2, 2), rng.uniform(a, height)])
        if p[2] > a and np.all(np.linalg.norm(x - p, axis=1) > radii[:len(x)] + a):
            x = np.vstack([x, p])
    return x


# -- Swan & Brady's tensor, transcribed -------------------------------------------------------------

def swan_brady(x, a, mu):
    """The (3N, 3N) Rotne-Prager mobility of N equal spheres of radius ``a`` above a no-slip wall at
    z = 0, Swan & Brady (Phys. Fluids 19, 113306, 2007), appendix, entry by entry.

    Their dimensionless variables: lengths in units of ``a``, mobilities in units of
    ``1 / (6 pi mu a)``.  For the velocity of sphere i (component alpha) from the force on sphere j
    (component beta): ``r = (x_i - x_j) / a``; ``R = (x_i - x_j*) / a`` from the image of j below
    the wall, ``e = R / |R|``; ``h_hat = h_j / (R . e_z)`` with ``h_j = z_j / a``.  The pair term is
    the free-space Rotne-Prager tensor of ``r`` plus the wall's terms; the self term is their
    near-wall self-mobility with ``h = z_i / a``.  (The paper's expressions as also reproduced in
    the rigid-multiblob code of Usabiaga, Donev et al., github.com/stochasticHydroTools/
    RigidMultiblobsWall, mobility/mobility.py.)
    """
    n = len(x)
    M = np.zeros((3 * n, 3 * n))
    for i in range(n):
        h = x[i][2] / a
        for alpha in range(3):
            if alpha < 2:
                M[3 * i + alpha, 3 * i + alpha] = 1 - (9 / h - 2 / h**3 + 1 / h**5) / 16
            else:
                M[3 * i + alpha, 3 * i + alpha] = 1 - (9 / h - 4 / h**3 + 1 / h**5) / 8
        for j in range(n):
            if j == i:
                continue
            r = [(x[i][k] - x[j][k]) / a for k in range(3)]
            rn = math.sqrt(r[0]**2 + r[1]**2 + r[2]**2)
            R = [(x[i][0] - x[j][0]) / a, (x[i][1] - x[j][1]) / a, (x[i][2] + x[j][2]) / a]
            Rn = math.sqrt(R[0]**2 + R[1]**2 + R[2]**2)
            e = [R[k] / Rn for k in range(3)]
            e3 = e[2]
            hh = (x[j][2] / a) / R[2]
            for alpha in range(3):
                for beta in range(3):
                    d_ab = 1.0 if alpha == beta else 0.0
                    d_a3 = 1.0 if alpha == 2 else 0.0
                    d_b3 = 1.0 if beta == 2 else 0.0
                    free = (0.75 / rn * (1 + 2 / (3 * rn**2)) * d_ab
                            + 0.75 / rn * (1 - 2 / rn**2) * r[alpha] * r[beta] / rn**2)
                    wall = (
                        -0.25 * (3 * (1 - 6 * hh * (1 - hh) * e3**2) / Rn
                                 - 6 * (1 - 5 * e3**2) / Rn**3
                                 + 10 * (1 - 7 * e3**2) / Rn**5) * e[alpha] * e[beta]
                        - 0.25 * (3 * (1 + 2 * hh * (1 - hh) * e3**2) / Rn
                                  + 2 * (1 - 3 * e3**2) / Rn**3
                                  - 2 * (1 - 5 * e3**2) / Rn**5) * d_ab
                        + 0.5 * (3 * hh * (1 - 6 * (1 - hh) * e3**2) / Rn
                                 - 6 * (1 - 5 * e3**2) / Rn**3
                                 + 10 * (2 - 7 * e3**2) / Rn**5) * e[alpha] * e3 * d_b3
                        + 0.5 * (3 * hh / Rn - 10 / Rn**5) * d_a3 * e3 * e[beta]
                        - (3 * hh**2 * e3**2 / Rn + 3 * e3**2 / Rn**3
                           + (2 - 15 * e3**2) / Rn**5) * d_a3 * d_b3)
                    M[3 * i + alpha, 3 * j + beta] = free + wall
    return M / (6 * math.pi * mu * a)


@pytest.mark.parametrize("seed", range(6))
def test_rpy_wall_is_swan_and_brady(seed):
    # Two evaluations of the same closed form in different variables (the module's: Faxen's
    # operators on Blake's tensor in R, z_i, z_j; the paper's: R/a, e, h_hat): they agree to
    # round-off, ~1e-15 |M| (terms up to (a/R)^5 of size ~|M|, no cancellation beyond 10x);
    # 1e-12 leaves room.  Heights from 1.02 a (near contact with the wall) to 8 a.
    rng = np.random.default_rng(seed)
    n, a, mu = 8, 0.25, float(rng.uniform(0.5, 2.0))
    x = spheres_above_wall(rng, n, a, span=3.0, height=8 * a, first=[0.0, 0.0, 1.02 * a])
    M = hydro.mobility_3n(x, a, mu, "rpy-wall")
    ref = swan_brady(x, a, mu)
    assert np.max(np.abs(M - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_unequal_radii_are_faxen_operators_on_blake():
    # rpy-wall = (1 + a_i^2/6 lap_i)(1 + a_j^2/6 lap_j) applied to oseen-wall's pair block (Blake's
    # tensor plus the Stokeslet), here by finite differences: fourth-order five-point second
    # derivatives with step d, nested for lap_i lap_j.  Truncation ~ d^4 |f^(6)| / 90 per
    # Laplacian, |f^(6)| <~ 6! |f| / s^6 with s ~ 0.95 the distance to the other sphere: 1e-7 |f|,
    # times alpha <= 0.015; rounding of the nested stencil ~ eps (sum |w|)^2 alpha beta ~ 1e-10 |f|.
    # So ~2e-9 of the block (measured 4e-9); 2e-8 leaves 5x and is 1e-6 of the finite-size terms
    # (5-8% of the block).  The radii swapped (a_i <-> a_j) miss by 2e-2.
    d = 0.01
    c = np.array([-1.0, 16.0, -30.0, 16.0, -1.0]) / (12 * d * d)
    steps = np.array([-2, -1, 0, 1, 2]) * d
    # stencil offsets of one Laplacian: (15, 3), weights (15,), the centre counted three times
    offsets = np.array([s * np.eye(3)[k] for k in range(3) for s in steps])
    weights = np.tile(c, 3)
    xi, xj = np.array([0.3, -0.2, 0.6]), np.array([-0.4, 0.5, 0.9])
    for ai, aj in ((0.1, 0.3), (0.3, 0.1), (0.2, 0.2)):
        point = lambda p, q: hydro.pair_blocks(p, q, 0.0, 0.0, 1.0, "oseen-wall")
        G = point(xi, xj)
        lap_i = np.einsum("k,kab->ab", weights, point(xi + offsets, xj))
        lap_j = np.einsum("k,kab->ab", weights, point(xi, xj + offsets))
        both = np.einsum("k,l,klab->ab", weights, weights,
                         point(xi + offsets[:, None, :], xj + offsets[None, :, :]))
        faxen = G + ai**2 / 6 * lap_i + aj**2 / 6 * lap_j + ai**2 * aj**2 / 36 * both
        M = hydro.pair_blocks(xi, xj, ai, aj, 1.0, "rpy-wall")
        assert np.max(np.abs(M - faxen)) <= 2e-8 * np.max(np.abs(M))
        # and the finite-size terms checked are not small against that tolerance
        assert np.max(np.abs(M - G)) > 1e-3 * np.max(np.abs(M))


def test_pair_blocks_are_reciprocal_for_unequal_spheres():
    # M_ji = M_ij^T: not built in (the block of (i, j) images sphere j, the block of (j, i)
    # sphere i; the Laplacians act on different heights), so it tests the Faxen terms; round-off.
    rng = np.random.default_rng(5)
    a = rng.uniform(0.05, 0.3, 10)
    x = spheres_above_wall(rng, 10, a)
    i, j = np.triu_indices(10, 1)
    for model in WALL:
        Mij = hydro.pair_blocks(x[i], x[j], a[i], a[j], 1.0, model)
        Mji = hydro.pair_blocks(x[j], x[i], a[j], a[i], 1.0, model)
        assert np.max(np.abs(Mij - np.swapaxes(Mji, 1, 2))) <= 1e-14 * np.max(np.abs(Mij))


def test_no_slip_on_the_wall():
    # Blake's tensor vanishes for a point on the wall, whatever the source; so does (1 + a_j^2/6
    # lap_j) of it, the rpy-wall block seen by a point-sized sphere (a_i = 0) on the wall.  The
    # free-space and image parts cancel: round-off of the free part, ~1e-16 relative.
    rng = np.random.default_rng(2)
    xj = spheres_above_wall(rng, 20, 0.2)
    xi = np.column_stack([rng.uniform(-1, 1, (20, 2)), np.zeros(20)])
    for model, aj in (("oseen-wall", 0.0), ("rpy-wall", 0.2)):
        M = hydro.pair_blocks(xi, xj, 0.0, aj, 1.0, model)
        free = hydro.pair_blocks(xi, xj, 0.0, aj, 1.0, FREE_OF[model])
        assert np.max(np.abs(M)) <= 1e-14 * np.max(np.abs(free))


def test_self_block_is_the_image_at_coincidence():
    # Swan & Brady's self-mobility is their pair formula's wall part with the two spheres on top
    # of each other (R = 2 z e_z); round-off.
    rng = np.random.default_rng(4)
    a = rng.uniform(0.05, 0.3, 12)
    x = spheres_above_wall(rng, 12, a)
    S = hydro.self_blocks(x, a, 1.3, "rpy-wall") - hydro.self_blocks(x, a, 1.3, "rpy")
    W = hydro.wall_image_blocks(x, x, a, a, 1.3, "rpy-wall")
    assert np.max(np.abs(S - W)) <= 1e-14 * np.max(np.abs(S))
    assert np.array_equal(hydro.self_blocks(x, a, 1.3, "oseen-wall"),
                          hydro.self_blocks(x, a, 1.3, "rpy-wall"))


def test_self_mobility_far_from_the_wall_is_lorentz():
    # 6 pi mu a M_ii - 1 = -9/16 a/z (parallel), -9/8 a/z (normal) + O((a/z)^3) (Lorentz 1907):
    # the remainder's fitted order is 3 (the (a/z)^3 term of the series).
    z = np.array([20.0, 40.0, 80.0])
    a = 1.0
    x = np.column_stack([np.zeros((3, 2)), z])
    S = 6 * math.pi * hydro.self_blocks(x, a, 1.0, "rpy-wall")
    for k, lead in ((0, -9 / 16), (2, -9 / 8)):
        rest = S[:, k, k] - 1 - lead * a / z
        assert fitted_order(z, rest) == pytest.approx(-3.0, abs=0.02)
    assert np.all(S[:, 0, 1] == 0) and np.all(S[:, 0, 2] == 0)


# -- positive definite, symmetric, invariant ------------------------------------------------------

@pytest.mark.parametrize("seed", range(8))
def test_rpy_wall_is_symmetric_positive_definite(seed):
    # Random separated spheres of unequal radii above the wall, N up to 30, with one sphere 1e-6 a
    # from the wall and one pair 1e-6 from contact: the smallest eigenvalue stays positive (a
    # double surface average of a positive Green's function), by a margin (measured >= 0.05 of
    # the largest) far above the eigenvalue round-off 3N eps |M| ~ 1e-13 |M|.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 31))
    a = rng.uniform(0.05, 0.2, n)
    x = spheres_above_wall(rng, n - 1, a[:-1], span=2.0, height=1.0,
                           first=[0.0, 0.0, a[0] * (1 + 1e-6)])
    while True:                 # the last sphere just off contact with sphere 1, where it fits
        u = rng.normal(size=3)
        p = x[1] + (a[1] + a[-1]) * (1 + 1e-6) * u / np.linalg.norm(u)
        others = np.arange(n - 1) != 1
        if p[2] > a[-1] and np.all(np.linalg.norm(x - p, axis=1)[others] > a[:-1][others] + a[-1]):
            break
    x = np.vstack([x, p])
    hydro.check_spheres(x, a, "rpy-wall")
    M = hydro.mobility_3n(x, a, 1.0, "rpy-wall")
    assert np.array_equal(M, M.T)
    lam = np.linalg.eigvalsh(M)
    assert lam[0] > 1e-3 * lam[-1]
    hydro.mobility_cholesky(x, a, 1.0, "rpy-wall")


def test_oseen_wall_is_symmetric_and_positive_definite_when_spheres_are_small():
    # Point forces (Blake) with the near-wall self-mobility: symmetric always, and positive
    # definite for spheres small against their distances (here a / distance <= 0.1).
    rng = np.random.default_rng(7)
    x = spheres_above_wall(rng, 12, 0.25, span=3.0, height=2.0)
    M = hydro.mobility_3n(x, 0.02, 1.0, "oseen-wall")
    assert np.array_equal(M, M.T)
    assert np.linalg.eigvalsh(M)[0] > 0


@pytest.mark.parametrize("model", WALL)
def test_wall_mobility_is_invariant_under_the_wall_symmetries(model):
    # Rotations about the z axis, reflections in vertical planes and horizontal translations
    # leave the wall in place: M(Q x + b) = Q M(x) Q^T blockwise; round-off.
    rng = np.random.default_rng(3)
    a = rng.uniform(0.05, 0.15, 6)
    x = spheres_above_wall(rng, 6, a)
    M = hydro.mobility_3n(x, a, 1.3, model)
    th = 0.7
    rot = np.array([[math.cos(th), -math.sin(th), 0], [math.sin(th), math.cos(th), 0], [0, 0, 1]])
    for Q in (rot, np.diag([-1.0, 1.0, 1.0]) @ rot):
        b = np.array([0.3, -1.1, 0.0])
        Qb = np.kron(np.eye(6), Q)
        assert np.allclose(hydro.mobility_3n(x @ Q.T + b, a, 1.3, model), Qb @ M @ Qb.T,
                           rtol=0, atol=1e-14 * np.max(np.abs(M)))


# -- limits --------------------------------------------------------------------------------------

@pytest.mark.parametrize("model", WALL)
def test_far_from_the_wall_the_free_mobility_returns(model):
    # A cloud lifted to height H: M_wall - M_free = L / H + O(1/H^2), where L is the image of a point
    # force at its own height, -3/(32 pi mu) (I - e_z e_z^T) - 3/(16 pi mu) e_z e_z^T, the same in
    # every block (pairs here; the selves, Lorentz's -9/16 a/z and -9/8 a/z, are tested below).
    # Fitted orders: 1 for the difference, 2 for what the 1/H term leaves (measured -0.998,
    # -1.994 on H = 50 ... 400, for a cloud of size 1).
    rng = np.random.default_rng(8)
    a = rng.uniform(0.05, 0.1, 5)
    x0 = spheres_above_wall(rng, 5, a, span=1.0, height=1.0)
    mu = 1.3
    L = np.diag([-3 / 32, -3 / 32, -3 / 16]) / (math.pi * mu)
    i, j = np.triu_indices(5, 1)
    H = np.array([50.0, 100.0, 200.0, 400.0])
    diff, rest = [], []
    for Hk in H:
        x = x0 + [0, 0, Hk]
        D = hydro.wall_image_blocks(x[i], x[j], a[i], a[j], mu, model)
        assert np.allclose(D, hydro.pair_blocks(x[i], x[j], a[i], a[j], mu, model)
                           - hydro.pair_blocks(x[i], x[j], a[i], a[j], mu, FREE_OF[model]),
                           rtol=0, atol=1e-15)
        diff.append(np.max(np.abs(D)))
        rest.append(np.max(np.abs(D - L / Hk)))
    assert fitted_order(H, diff) == pytest.approx(-1.0, abs=0.01)
    assert fitted_order(H, rest) == pytest.approx(-2.0, abs=0.05)


def test_rpy_wall_and_oseen_wall_agree_to_leading_order_in_a_over_r():
    # As rpy and oseen do: spreading a cloud by lambda (heights included) at fixed radii, the pair
    # blocks fall as 1/lambda and their difference (the finite-size terms, alpha lap G ~ a^2 /
    # lambda^3; the self blocks are shared) as 1/lambda^3: relative order (a / lambda)^2.
    rng = np.random.default_rng(9)
    a = rng.uniform(0.05, 0.1, 6)
    x0 = spheres_above_wall(rng, 6, a, span=1.0, height=1.0)
    lam = np.array([4.0, 8.0, 16.0, 32.0])
    wall, free, size = [], [], []
    for s in lam:
        M = {m: hydro.mobility_3n(s * x0, a, 1.0, m) for m in hydro.MOBILITIES if m != "stokes"}
        wall.append(np.max(np.abs(M["rpy-wall"] - M["oseen-wall"])))
        free.append(np.max(np.abs(M["rpy"] - M["oseen"])))
        off = ~np.kron(np.eye(6, dtype=bool), np.ones((3, 3), bool))
        size.append(np.max(np.abs(M["oseen-wall"][off])))
    assert fitted_order(lam, wall) == pytest.approx(-3.0, abs=0.05)
    assert fitted_order(lam, free) == pytest.approx(-3.0, abs=0.05)
    assert fitted_order(lam, np.array(wall) / np.array(size)) == pytest.approx(-2.0, abs=0.05)


def test_rpy_wall_tends_to_oseen_wall_as_the_spheres_shrink():
    # At fixed positions the pair blocks differ by alpha lap_i G + beta lap_j G + ..., order a^2.
    rng = np.random.default_rng(10)
    x = spheres_above_wall(rng, 6, 0.2)
    i, j = np.triu_indices(6, 1)
    radii = np.array([0.01, 0.02, 0.04, 0.08])
    diff = [np.max(np.abs(hydro.pair_blocks(x[i], x[j], a, a, 1.0, "rpy-wall")
                          - hydro.pair_blocks(x[i], x[j], a, a, 1.0, "oseen-wall"))) for a in radii]
    assert fitted_order(radii, diff) == pytest.approx(2.0, abs=0.02)


# -- through the force law -----------------------------------------------------------------------

@pytest.mark.parametrize("model", WALL)
def test_resistance_and_drag_through_a_wall_mobility(model):
    rng = np.random.default_rng(11)
    a = np.full(5, 0.01 if model == "oseen-wall" else 0.1)
    x = spheres_above_wall(rng, 5, 0.1)
    f = rng.normal(size=(5, 3))
    M = hydro.mobility_3n(x, a, 1.0, model)
    v = (M @ f.ravel()).reshape(5, 3)
    assert np.allclose(hydro.drag_forces(x, a, v, 1.0, model), -f, rtol=1e-12, atol=1e-12)
    assert np.allclose(hydro.resistance_3n(x, a, 1.0, model) @ M, np.eye(15), atol=1e-10)


@pytest.mark.parametrize("model", WALL)
def test_a_sphere_on_or_below_the_wall_is_refused_in_one_line(model):
    x = np.array([[0.0, 0, 0.5], [1.0, 0, 0.5], [2.0, 0, 0.1], [3.0, 0, -1.0]])
    for call in (lambda: hydro.mobility_3n(x, 0.1, 1.0, model),
                 lambda: hydro.check_spheres(x, 0.1, model),
                 lambda: hydro.mobility_cholesky(x, 0.1, 1.0, model),
                 lambda: hydro.velocity_jacobian(x, 0.1, np.ones((4, 3)), 1.0, model)):
        with pytest.raises(hydro.HydroError, match=r"^sphere 2 is not above the wall") as err:
            call()
        message = str(err.value)
        assert "\n" not in message and "wall" in message and "1 more" in message
    hydro.check_spheres(x, 0.1)                       # free space: only overlap matters
    hydro.mobility_3n(x, 0.1, 1.0, "rpy")


def test_free_space_collinear_helpers_refuse_a_wall_mobility():
    calls = (lambda m: hydro.pair_coefficients(0.5, 0.1, 0.1, 1.0, m),
             lambda m: hydro.pair_mobility(0.5, 0.1, 1.0, m),
             lambda m: hydro.mobility_matrix(0.5, 0.5, 0.1, 1.0, m),
             lambda m: hydro.mobility_derivatives(0.5, 0.5, 0.1, 1.0, m),
             lambda m: hydro.resistance_matrix(0.5, 0.5, 0.1, 1.0, m),
             lambda m: hydro.arm_mobility(0.5, 0.5, 0.1, 1.0, m),
             lambda m: hydro.arm_mobility_derivatives(0.5, 0.5, 0.1, 1.0, m),
             lambda m: hydro.mean_velocity_one_form(0.5, 0.5, 0.1, 1.0, m))
    for model in WALL:
        for call in calls:
            with pytest.raises(hydro.HydroError, match="is a wall mobility.*use mobility_3n"):
                call(model)


@pytest.mark.parametrize("model", ["rpy-wall", "oseen-wall"])
def test_the_few_pairs_path_is_the_array_path(model):
    """A few pairs (at most hydro.SMALL_BATCH) have their image coefficients evaluated on Python
    floats, more on arrays: the same expressions in IEEE double, so the same blocks to the bit,
    for equal and unequal radii, and the complex step (always the array path) agrees with the
    real blocks' real part."""
    rng = np.random.default_rng(7)
    n = hydro.SMALL_BATCH + 5
    xi = rng.uniform(-1, 1, (n, 3)) + [0, 0, 1.5]
    xj = rng.uniform(-1, 1, (n, 3)) + [0, 0, 1.5]
    ai, aj = rng.uniform(0.05, 0.2, n), rng.uniform(0.05, 0.2, n)
    many = hydro.wall_image_blocks(xi, xj, ai, aj, 1.3, model)          # the array path
    for k in (slice(0, 1), slice(2, 5), slice(0, hydro.SMALL_BATCH)):
        few = hydro.wall_image_blocks(xi[k], xj[k], ai[k], aj[k], 1.3, model)
        assert np.array_equal(few, many[k])
        same = hydro.wall_image_blocks(xi[k][None], xj[k][None], 0.1, 0.1, 1.3, model)[0]
        both = hydro.wall_image_blocks(np.concatenate([xi[k]] * 6), np.concatenate([xj[k]] * 6),
                                       0.1, 0.1, 1.3, model)[:len(xi[k])]
        assert np.array_equal(same, both)
    step = hydro.wall_image_blocks(xi[:3] + 1e-30j, xj[:3], ai[:3], aj[:3], 1.3, model)
    assert np.allclose(step.real, many[:3], rtol=1e-15, atol=0)
