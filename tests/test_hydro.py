import math

import numpy as np
import pytest

from conftest import fitted_order
from mjswim import hydro


def test_oseen_arm_mobility_is_ode1_ode2():
    L1, L2, a = 0.43, 0.61, 0.07
    G, _ = hydro.arm_mobility(L1, L2, a, 1.0, "oseen")
    cross = (1 / (6 * a) - 1 / (4 * L1) - 1 / (4 * L2) + 1 / (4 * (L1 + L2))) / math.pi
    expected = np.array([[(1 / (2 * L1) - 1 / (3 * a)) / math.pi, cross],
                         [cross, (1 / (2 * L2) - 1 / (3 * a)) / math.pi]])
    assert np.allclose(G, expected, rtol=1e-14)


def test_mean_velocity_is_eq_golestanian6():
    # x' = (1/(L1+L2) - 1/L2) f1/(12 pi) + (1/(L1+L2) - 1/L1) f3/(12 pi), with f1 = T1, f3 = -T2
    L1, L2, a = 0.43, 0.61, 0.07
    T = np.array([0.3, -0.8])
    _, w = hydro.arm_mobility(L1, L2, a, 1.0, "oseen")
    s = L1 + L2
    expected = ((1 / s - 1 / L2) * T[0] + (1 / s - 1 / L1) * (-T[1])) / (12 * math.pi)
    assert w @ T == pytest.approx(expected, rel=1e-13)


def test_stokes_mobility_gives_no_mean_velocity():
    _, w = hydro.arm_mobility(0.5, 0.5, 0.1, 1.0, "stokes")
    assert np.all(w == 0.0)


@pytest.mark.parametrize("model", hydro.FREE_MOBILITIES)
def test_derivatives_against_finite_differences(model):
    L, a, h = np.array([0.45, 0.58]), 0.08, 1e-6
    dG, dw = hydro.arm_mobility_derivatives(*L, a, 1.0, model)
    for k in range(2):
        e = np.eye(2)[k] * h
        Gp, wp = hydro.arm_mobility(*(L + e), a, 1.0, model)
        Gm, wm = hydro.arm_mobility(*(L - e), a, 1.0, model)
        assert np.allclose(dG[k], (Gp - Gm) / (2 * h), atol=1e-7)
        assert np.allclose(dw[k], (wp - wm) / (2 * h), atol=1e-7)
    dc = hydro.paper_velocity_coefficient_derivatives(*L, a)
    for k in range(2):
        e = np.eye(2)[k] * h
        num = (hydro.paper_velocity_coefficients(*(L + e), a)
               - hydro.paper_velocity_coefficients(*(L - e), a)) / (2 * h)
        assert np.allclose(dc[k], num, atol=1e-7)


def test_rpy_is_oseen_times_finite_size_factor():
    r, a = 0.37, 0.05
    m_oseen, _ = hydro.pair_mobility(r, a, 1.0, "oseen")
    m_rpy, _ = hydro.pair_mobility(r, a, 1.0, "rpy")
    assert m_rpy == pytest.approx(m_oseen * (1 - 2 * a**2 / (3 * r**2)), rel=1e-14)


def test_paper_velocity_is_the_small_radius_limit_of_the_exact_one():
    # eq. V_0 keeps the leading order in a/L of the exact Oseen mean velocity c(L) . L'
    alphas = np.array([0.0025, 0.005, 0.01])
    err = []
    for a in alphas:
        exact = hydro.mean_velocity_one_form(0.45, 0.55, a, 1.0, "oseen")
        paper = hydro.paper_velocity_coefficients(0.45, 0.55, a)
        err.append(np.max(np.abs(exact - paper)) / np.max(np.abs(paper)))
    assert fitted_order(alphas, err) == pytest.approx(1.0, abs=0.1)


def test_geometry_errors():
    with pytest.raises(hydro.HydroError, match="overlap"):
        hydro.resistance_matrix(0.15, 0.5, 0.1, 1.0, "oseen")
    with pytest.raises(hydro.HydroError, match="diverged"):
        hydro.check_geometry(float("nan"), 0.5, 0.1)
    with pytest.raises(ValueError, match="mobility"):
        hydro.check_mobility("lattice-boltzmann")


def test_resistance_inverts_mobility():
    R = hydro.resistance_matrix(0.5, 0.5, 0.1, 1.0, "oseen")
    assert np.allclose(R @ hydro.mobility_matrix(0.5, 0.5, 0.1, 1.0, "oseen"), np.eye(3))


# -- N spheres in 3D ------------------------------------------------------------------------------

@pytest.mark.parametrize("model", hydro.FREE_MOBILITIES)
def test_collinear_3d_mobility_projects_onto_the_paper_matrix(model):
    # Three equal spheres on the x axis, forces along x: the xx entries are eqs. oseen1-oseen3.
    L1, L2, a = 0.43, 0.61, 0.07
    x = np.array([[0.0, 0, 0], [L1, 0, 0], [L1 + L2, 0, 0]])
    M3 = hydro.mobility_3n(x, a, 1.0, model)
    assert np.allclose(M3[0::3, 0::3], hydro.mobility_matrix(L1, L2, a, 1.0, model), rtol=1e-14)


def test_rpy_block_is_the_published_pair_mobility():
    # shared/paper/README.md: (1/(8 pi mu r)) [(1 + 2a^2/(3r^2)) I + (1 - 2a^2/r^2) r r^T / r^2]
    a, d = 0.05, np.array([0.1, -0.2, 0.25])
    r = np.linalg.norm(d)
    M = hydro.mobility_3n(np.array([[0.0, 0, 0], d]), a, 1.0, "rpy")
    expected = ((1 + 2 * a**2 / (3 * r**2)) * np.eye(3) + (1 - 2 * a**2 / r**2) * np.outer(d, d) / r**2) \
        / (8 * math.pi * r)
    assert np.allclose(M[:3, 3:], expected, rtol=1e-14)


@pytest.mark.parametrize("model", hydro.FREE_MOBILITIES)
def test_3d_mobility_is_symmetric_and_rotation_covariant(model):
    rng = np.random.default_rng(3)
    x = rng.normal(size=(5, 3))
    a = rng.uniform(0.02, 0.08, size=5)
    M = hydro.mobility_3n(x, a, 1.3, model)
    assert np.allclose(M, M.T, rtol=0, atol=0)
    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Qb = np.kron(np.eye(5), Q)
    assert np.allclose(hydro.mobility_3n(x @ Q.T, a, 1.3, model), Qb @ M @ Qb.T, atol=1e-13)


def test_pair_coefficient_derivatives_against_finite_differences():
    h = 1e-6
    for model in hydro.FREE_MOBILITIES:
        _, _, dA, dB = hydro.pair_coefficients(0.3, 0.05, 0.07, 1.0, model)
        Ap, Bp, _, _ = hydro.pair_coefficients(0.3 + h, 0.05, 0.07, 1.0, model)
        Am, Bm, _, _ = hydro.pair_coefficients(0.3 - h, 0.05, 0.07, 1.0, model)
        assert dA == pytest.approx((Ap - Am) / (2 * h), rel=1e-7, abs=1e-12)
        assert dB == pytest.approx((Bp - Bm) / (2 * h), rel=1e-7, abs=1e-12)


def test_rpy_stays_positive_definite_near_contact_where_oseen_does_not():
    # Eight equal spheres in a line, each pair 1e-3 a from contact: the point-force (Oseen)
    # mobility has a negative eigenvalue there (-0.0072), RPY's smallest is 0.106.
    a = 0.1
    x = np.array([[2 * a * (1 + 1e-3) * k, 0, 0] for k in range(8)])
    hydro.mobility_cholesky(x, a, 1.0, "rpy")
    with pytest.raises(hydro.HydroError, match="not positive definite"):
        hydro.mobility_cholesky(x, a, 1.0, "oseen")


def test_drag_forces_invert_the_mobility_and_overlap_is_refused():
    rng = np.random.default_rng(1)
    x = rng.normal(size=(4, 3))
    a = np.full(4, 0.05)
    f = rng.normal(size=(4, 3))
    v = (hydro.mobility_3n(x, a, 1.0, "rpy") @ f.ravel()).reshape(4, 3)
    assert np.allclose(hydro.drag_forces(x, a, v, 1.0, "rpy"), -f, rtol=1e-12, atol=1e-12)
    with pytest.raises(hydro.HydroError, match="spheres 0 and 1 overlap"):
        hydro.check_spheres(np.array([[0.0, 0, 0], [0.09, 0, 0]]), 0.05)


# -- the vectorised N-sphere law and its derivative -----------------------------------------------

def _mobility_by_pairs(x, a, mu, model):
    """The N-sphere mobility by a loop over pairs, block by block from pair_coefficients."""
    n = len(x)
    M = np.zeros((3 * n, 3 * n))
    for i in range(n):
        M[3 * i:3 * i + 3, 3 * i:3 * i + 3] = np.eye(3) / (6.0 * math.pi * mu * a[i])
        for j in range(i + 1, n):
            d = x[j] - x[i]
            r = float(np.linalg.norm(d))
            A, B, _, _ = hydro.pair_coefficients(r, a[i], a[j], mu, model)
            M[3 * i:3 * i + 3, 3 * j:3 * j + 3] = M[3 * j:3 * j + 3, 3 * i:3 * i + 3] = \
                A * np.eye(3) + B * np.outer(d, d) / (r * r)
    return M


@pytest.mark.parametrize("model", hydro.FREE_MOBILITIES)
def test_vectorised_mobility_is_the_loop_over_pairs(model):
    # Same formula, evaluated per pair or for all pairs at once: round-off (a few ulp of |M|).
    rng = np.random.default_rng(12)
    x = rng.normal(size=(15, 3)) * 2
    a = rng.uniform(0.02, 0.08, 15)
    M = hydro.mobility_3n(x, a, 0.7, model)
    ref = _mobility_by_pairs(x, a, 0.7, model)
    assert np.max(np.abs(M - ref)) <= 1e-15 * np.max(np.abs(ref))


def test_check_spheres_names_the_first_overlapping_pair():
    # Pairs (1, 3) and (2, 3) overlap: the first in the order (0, 1), (0, 2), ..., (1, 2), ...
    x = np.array([[0.0, 0, 0], [1.0, 0, 0], [1.15, 0, 0], [1.09, 0, 0]])
    with pytest.raises(hydro.HydroError, match=r"^spheres 1 and 3 overlap: their centres are 0\.09 "
                       r"apart, less than the sum of their radii 0\.1\. "):
        hydro.check_spheres(x, 0.05)
    hydro.check_spheres(x[:3], 0.05)


def test_the_vectorised_law_is_the_pair_loop_and_much_cheaper_than_it():
    # The 3N x 3N mobility of a 40-sphere chain, built by the vectorised law and pair by pair
    # through pair_blocks / self_blocks (the same formulas, one pair at a time): equal to
    # round-off, and the vectorised law at least 5x cheaper in the same run (measured 100x
    # here; both timed as the best of three, so a loaded machine slows both alike).
    import time
    x = np.array([[0.25 * k, 0.01 * (k % 3), 0.0] for k in range(40)])
    a = np.full(len(x), 0.1)

    def loop():
        n = len(x)
        M = np.zeros((3 * n, 3 * n))
        selfs = hydro.self_blocks(x, a, 1.0, "rpy")
        for i in range(n):
            M[3 * i:3 * i + 3, 3 * i:3 * i + 3] = selfs[i]
            for j in range(n):
                if i != j:
                    M[3 * i:3 * i + 3, 3 * j:3 * j + 3] = hydro.pair_blocks(
                        x[i], x[j], a[i], a[j], 1.0, "rpy")
        return M

    def best(f):
        out, t = None, math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            out = f()
            t = min(t, time.perf_counter() - t0)
        return out, t

    M_vec, t_vec = best(lambda: hydro.mobility_3n(x, a, 1.0, "rpy"))
    M_loop, t_loop = best(loop)
    assert np.abs(M_vec - M_loop).max() <= 1e-13 * np.abs(M_vec).max()
    assert t_loop > 5 * t_vec


@pytest.mark.parametrize("model", hydro.MOBILITIES)
@pytest.mark.parametrize("n", [2, 7, 30])
def test_velocity_jacobian_against_central_differences(model, n):
    # Central differences with step h: truncation h^2/6 |v'''| ~ (h / s)^2 |J| for the smallest
    # distance s >= 0.1 here (~1e-10 |J| at h = 1e-6), rounding eps |M f| / h ~ 1e-10 |J| (the
    # self terms make |M f| ~ |J|).  So 1e-7 |J| is 1000x above the scheme's error; an error in
    # the Jacobian (a missed block, a transpose) is of order |J|.
    rng = np.random.default_rng(n)
    a = rng.uniform(0.03, 0.06, n)
    x = np.zeros((0, 3))
    while len(x) < n:           # separated spheres, each above its radius from z = 0
        p = np.array([*rng.uniform(-0.8, 0.8, 2), rng.uniform(0.1, 1.0)])
        if np.all(np.linalg.norm(x - p, axis=1) > 0.1):
            x = np.vstack([x, p])
    f = rng.normal(size=(n, 3))
    J = hydro.velocity_jacobian(x, a, f, 1.2, model)
    h = 1e-6
    num = np.zeros_like(J)
    for k in range(3 * n):
        e = np.zeros(3 * n)
        e[k] = h
        vp = hydro.mobility_3n(x + e.reshape(n, 3), a, 1.2, model) @ f.ravel()
        vm = hydro.mobility_3n(x - e.reshape(n, 3), a, 1.2, model) @ f.ravel()
        num[:, k] = (vp - vm) / (2 * h)
    if model == "stokes":
        assert np.all(J == 0)
    else:
        assert np.max(np.abs(J - num)) <= 1e-7 * np.max(np.abs(J))


def test_velocity_jacobian_of_two_oseen_spheres_is_the_closed_form():
    # v_0 = (I + e e^T) f_1 / (8 pi mu r), e = d / r, d = x_1 - x_0 = r e_z, f_1 = e_x.  Moving
    # sphere 1 by s along z: v_0 = e_x / (8 pi mu (r + s)), so dv_0x/dz_1 = -1 / (8 pi mu r^2);
    # along x: e (e . f_1) = e s / r + O(s^2), so dv_0z/dx_1 = 1 / (8 pi mu r^2).  Free space is
    # invariant under translations: dv_0/dx_0 = -dv_0/dx_1.
    r = 0.5
    x = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, r]])
    f = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    J = hydro.velocity_jacobian(x, 0.05, f, 1.0, "oseen")
    assert J[0, 5] == pytest.approx(-1 / (8 * math.pi * r**2), rel=1e-14)
    assert J[2, 3] == pytest.approx(1 / (8 * math.pi * r**2), rel=1e-14)
    assert np.allclose(J[0:3, 0:3], -J[0:3, 3:6], rtol=0, atol=1e-15)


def test_one_state_of_a_few_spheres_on_a_line_is_the_array_path():
    # hydro._line_drag_one (floats, the Python force path's step) against line_drag_forces on a
    # stack of two states (the array path): the same matrix factorised by another code, so equal
    # to a few ulps of the force (cond(M) is below 10 here); the same refusal where Oseen is
    # indefinite (a row of spheres touching: 2 radii apart; overlap is the caller's check).
    rng = np.random.default_rng(7)
    for n in range(2, hydro.SMALL_LINE + 1):
        for _ in range(20):
            x = np.cumsum(rng.uniform(0.3, 1.0, n))
            a = rng.uniform(0.05, 0.1, n)
            v = rng.normal(size=n)
            for model in hydro.FREE_MOBILITIES:
                one = hydro.line_drag_forces(x, a, v, 1.3, model)
                many = hydro.line_drag_forces(np.stack([x, x]), a, np.stack([v, v]), 1.3, model)
                assert np.abs(one - many[0]).max() <= 1e-14 * np.abs(many[0]).max()
    x = 0.2 * np.arange(hydro.SMALL_LINE)
    for states in (x, np.stack([x, x])):
        with pytest.raises(hydro.HydroError, match="not positive definite"):
            hydro.line_drag_forces(states, 0.1, np.ones_like(states), 1.0, "oseen")
