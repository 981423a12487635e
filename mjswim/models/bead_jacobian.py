"""The bead model's vector field and its analytic Jacobian, vectorised over time points.

:class:`mjswim.models.beads.BeadModel` describes the swimmer (its state, arms, bends, subspace);
this module evaluates it.  :func:`evaluate` takes ``m`` time points at once and builds each
point's mobility once (:func:`mobility`, the one force law's blocks,
:func:`mjswim.hydro.self_blocks` and :func:`mjswim.hydro.pair_blocks` for all points and pairs
together), from which it gives the arm tensions, the sphere velocities, the arm lengths and
rates, the muscles' rates, the active power and, if asked, the Jacobian: what the orbit solvers'
rhs, linearisation and quadratures need, from one pass.

Notation (in the model's subspace coordinates, ``N d`` position components): ``B`` (N d, arms)
holds the arms' directions (arm k from sphere i to j, unit vector ``e_k``, pulls sphere i by
``+T_k e_k`` and sphere j by ``-T_k e_k``), ``F_b`` the bends' forces
(:meth:`mjswim.swimmers.BendSpec.forces`), ``f = B T + F_b`` the forces the spheres exert on the
fluid and ``v = M f`` their velocities; the arm lengths change as ``L' = -B^T v = G T - a`` with
``G = -B^T M B`` and ``a = B^T M F_b``.  The tensions solve ``S T = r`` (one row per arm; the
module docstring of :mod:`mjswim.models.beads`):

* prescribed p: ``(G T)_p = L_p'(t) - kappa (L_p - L_p(t)) + a_p``;
* spring s: ``T_s - c_s (G T)_s = k_s (L_s - rest_s) - c_s a_s``;
* muscle q: ``T_q = tau_q``.

The Jacobian (d/dx at fixed tau, and d/dtau) differentiates this exactly:

* ``V = dv/dx`` at fixed T: ``dM/dx [f]`` (:func:`mjswim.hydro.velocity_jacobian`, O(N^2) by
  complex steps of the pair blocks) plus ``M (K + H)``, where ``K = d(B T)/dx`` at fixed T is
  the arms' geometric stiffness (arm k: ``(T_k / L_k) (I - e_k e_k^T)`` in the blocks (i, j)
  and (j, i), minus it in (i, i) and (j, j)) and ``H = dF_b/dx`` the bends' (complex steps of
  their forces, three spheres per bend); both are sparse, so ``M (K + H)`` costs O(N^2 d^2);
* ``dL/dx = -B^T`` and ``dL'/dx`` at fixed T is ``-W - B^T V`` with ``W = d(B^T v)/dx`` at
  fixed v (row k: ``(v_i - v_j)^T (I - e_k e_k^T) / L_k`` at sphere j, minus it at i);
* the tensions from the linear system: ``dT/dx = -S^-1 dR/dx`` with ``dR/dx`` the rows' x
  derivatives at fixed T (prescribed: ``dL'/dx + kappa dL/dx``; spring:
  ``-c dL'/dx - k dL/dx``; muscle: 0), and ``dT/dtau = S^-1`` on the muscle rows;
* then ``dv/dx = V + M B dT/dx``, ``dv/dtau = M B dT/dtau``, and the muscles' rates by the
  chain rule (``L'`` total: ``dL'/dx + G dT/dx``).

Costs per time point: the mobility O(N^2) blocks, its derivatives O(N^2) (three or four complex
pair-block evaluations), and dense products O((N d)^2 arms) for ``M B dT/dx``; the tests check
the Jacobian against central differences of the field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .. import hydro

#: Bytes of the per-point work arrays one chunk of time points may hold (the mobility and its
#: products; the Jacobian itself is the caller's, (m, n, n)).
CHUNK_BYTES = 64 * 2**20


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The field at ``m`` time points: ``dy`` (n, m) the state's rates; ``T`` (m, arms) tensions,
    ``v`` (m, N d) sphere velocities (subspace coordinates), ``L``, ``dL`` (m, arms) arm lengths
    and rates, ``power`` (m,) of the active elements, ``J`` (m, n, n) the Jacobian (None unless
    asked)."""

    dy: np.ndarray
    T: np.ndarray
    v: np.ndarray
    L: np.ndarray
    dL: np.ndarray
    power: np.ndarray
    J: np.ndarray | None = None


def lab_positions(model, xs: np.ndarray) -> np.ndarray:
    """(m, N, 3) lab positions of subspace coordinates (m, N, d)."""
    return model.origin + xs @ model.basis.T


def check_geometry(model, x: np.ndarray) -> None:
    """Raise :class:`~mjswim.errors.HydroError` (one line naming the spheres, or the sphere and
    the wall) where spheres at lab positions ``x`` (m, N, 3) overlap, reach the wall, or are not
    finite."""
    # (array methods rather than np.all: the field calls this at every evaluation, where the
    # count of operations on small arrays is the cost)
    if not np.isfinite(x).all():
        raise hydro.HydroError("a sphere position is not finite: the integration diverged")
    i, j = model.iu
    d = x[:, j] - x[:, i]
    gap = np.sqrt(np.einsum("mpc,mpc->mp", d, d)) - model.contact
    ok = (gap > 0).all() and (not model.wall or (x[:, :, 2] > model.radii).all())
    if not ok:
        bad = ~(gap > 0).all(axis=1)
        if model.wall:
            bad |= ~(x[:, :, 2] > model.radii).all(axis=1)
        hydro.check_spheres(x[int(np.argmax(bad))], model.radii, model.mobility)   # raises


def mobility(model, x: np.ndarray, project: bool = True) -> np.ndarray:
    """(m, N d, N d) mobilities in the subspace at lab positions ``x`` (m, N, 3): the blocks of
    :func:`mjswim.hydro.mobility_3n` for every point at once, each projected on the subspace
    (``project`` False: the (m, 3N, 3N) lab mobilities themselves)."""
    m, N = x.shape[:2]
    Bs = model.basis if project else np.eye(3)
    d = Bs.shape[1]
    a = model.radii
    i, j = model.iu
    S = hydro.self_blocks(x, a, 1.0, model.mobility)                       # (m, N, 3, 3)
    P = hydro.pair_blocks(x[:, i], x[:, j], a[i], a[j], 1.0, model.mobility)   # (m, pairs, 3, 3)
    if project and not model.identity_basis:
        S = Bs.T @ S @ Bs
        P = Bs.T @ P @ Bs
    M = np.zeros((m, N, N, d, d))
    k = np.arange(N)
    M[:, k, k] = S
    M[:, i, j] = P
    M[:, j, i] = np.swapaxes(P, -1, -2)
    return M.transpose(0, 1, 3, 2, 4).reshape(m, N * d, N * d)


def lab_mobility(model, x: np.ndarray) -> np.ndarray:
    """(m, 3N, 3N): :func:`mjswim.hydro.mobility_3n` at lab positions ``x`` (m, N, 3), all at once."""
    return mobility(model, x, project=False)


# -- bends ----------------------------------------------------------------------------------------

def _bend_local(X: np.ndarray, kb: np.ndarray) -> np.ndarray:
    """Forces (..., 3, d) of bends on their three spheres (i, j, k) at positions X (..., 3, d):
    :meth:`mjswim.swimmers.BendSpec.forces`, written with sums of products so that a complex step
    passes through."""
    u, w = X[..., 0, :] - X[..., 1, :], X[..., 2, :] - X[..., 1, :]
    lu = np.sqrt((u * u).sum(axis=-1, keepdims=True))
    lw = np.sqrt((w * w).sum(axis=-1, keepdims=True))
    eu, ew = u / lu, w / lw
    c = (eu * ew).sum(axis=-1, keepdims=True)
    gi = (ew - c * eu) / lu
    gk = (eu - c * ew) / lw
    k = kb[:, None]
    out = np.empty(X.shape, dtype=gi.dtype)
    out[..., 0, :] = -k * gi
    out[..., 1, :] = k * (gi + gk)
    out[..., 2, :] = -k * gk
    return out


def bend_forces(model, xs: np.ndarray) -> np.ndarray:
    """(m, N, d) forces of the bends on the spheres at subspace coordinates ``xs`` (m, N, d)."""
    if not len(model.bend_spheres):
        return np.zeros(xs.shape)
    local = _bend_local(xs[:, model.bend_spheres], model.bend_stiffness)   # (m, bends, 3, d)
    m, d = xs.shape[0], xs.shape[2]
    # each sphere's share, summed by one product with the model's 0/1 scatter (N, bends 3)
    return model.bend_scatter @ local.reshape(m, -1, d)


def bend_hessian(model, xs: np.ndarray) -> np.ndarray:
    """``dF_b/dx`` of each bend on its own spheres, (m, bends, 3, d, 3, d): entry
    ``[.., r, c, s, q]`` is the change of the force on its sphere r (component c) per unit move
    of its sphere s along q; exact to round-off (complex steps of :func:`_bend_local`)."""
    X = xs[:, model.bend_spheres].astype(complex)                          # (m, bends, 3, d)
    m, nb, _, d = X.shape
    h = 1e-20 * float(model.radii.min())
    out = np.empty((m, nb, 3, d, 3, d))
    for s in range(3):
        for q in range(d):
            Xp = X.copy()
            Xp[:, :, s, q] += 1j * h
            out[:, :, :, :, s, q] = _bend_local(Xp, model.bend_stiffness).imag / h
    return out


# -- the field --------------------------------------------------------------------------------------

def _chunk(model, m: int) -> int:
    per_point = 8 * (9 * len(model.iu[0]) + 9 * model.N + 6 * model.nx * model.nx
                     + 2 * model.nx * model.n_arms)
    return max(1, min(m, CHUNK_BYTES // max(per_point, 1)))


def evaluate(model, t, Y, jacobian: bool = False) -> Evaluation:
    """The field of ``model`` at times ``t`` (m,) and states ``Y`` (n, m) (module docstring)."""
    t = np.atleast_1d(np.asarray(t, float))
    Y = np.asarray(Y, float).reshape(model.n, len(t))
    m = len(t)
    step = _chunk(model, m)
    if step >= m:
        return _evaluate(model, t, Y, jacobian)
    parts = [_evaluate(model, t[k:k + step], Y[:, k:k + step], jacobian) for k in range(0, m, step)]
    cat = lambda name, axis=0: np.concatenate([getattr(p, name) for p in parts], axis=axis)
    return Evaluation(dy=cat("dy", 1), T=cat("T"), v=cat("v"), L=cat("L"), dL=cat("dL"),
                      power=cat("power"), J=cat("J") if jacobian else None)


def _evaluate(model, t, Y, jacobian):
    m, N, d, nx, na = len(t), model.N, model.d, model.nx, model.n_arms
    pi, pj = model.pairs[:, 0], model.pairs[:, 1]
    xs = Y[:nx].T.reshape(m, N, d)
    tau = Y[nx:].T                                                       # (m, muscles)
    diff = xs[:, pj] - xs[:, pi]
    L = np.sqrt(np.einsum("mkc,mkc->mk", diff, diff))
    if not np.all(np.isfinite(L) & (L > 0)):
        raise hydro.HydroError("an arm length is not positive: the integration diverged")
    e = diff / L[..., None]                                              # (m, arms, d)
    x = lab_positions(model, xs)
    check_geometry(model, x)
    M = mobility(model, x)                                               # (m, Nd, Nd)
    Mr = M.reshape(m, nx, N, d)
    MB = (np.einsum("mxkc,mkc->mxk", Mr[:, :, pi], e)
          - np.einsum("mxkc,mkc->mxk", Mr[:, :, pj], e))                 # (m, Nd, arms)
    MBr = MB.reshape(m, N, d, na)
    G = -np.einsum("mkc,mkcl->mkl", e, MBr[:, pi] - MBr[:, pj])          # (m, arms, arms)
    Fb = bend_forces(model, xs)                                          # (m, N, d)
    vb = np.einsum("mxy,my->mx", M, Fb.reshape(m, nx))
    vbr = vb.reshape(m, N, d)
    a = np.einsum("mkc,mkc->mk", e, vbr[:, pi] - vbr[:, pj])             # B^T M F_b

    # the arms' linear system S T = r
    S = np.zeros((m, na, na))
    r = np.zeros((m, na))
    p, s, q = model.prescribed_idx, model.spring_idx, model.muscle_idx
    if len(p):
        phase = t[:, None] + model.pres_phase
        S[:, p] = G[:, p]
        r[:, p] = (-model.pres_amp * np.sin(phase)
                   - model.kappa * (L[:, p] - (model.pres_rest + model.pres_amp * np.cos(phase)))
                   + a[:, p])
    if len(s):
        c = model.spring_damping
        S[:, s] = -c[:, None] * G[:, s]
        S[:, s, s] += 1.0
        r[:, s] = model.spring_stiffness * (L[:, s] - model.spring_rest) - c * a[:, s]
    if len(q):
        S[:, q, q] = 1.0
        r[:, q] = tau
    try:
        T = np.linalg.solve(S, r[..., None])[..., 0]
    except np.linalg.LinAlgError:
        bad = next(k for k in range(m) if np.linalg.matrix_rank(S[k]) < na)
        raise hydro.HydroError(
            f"the prescribed arms' tensions are not determined at t* = {t[bad]:.6g} (their rates "
            "are not independent in this configuration: are some prescribed arms redundant?)") from None
    v = np.einsum("mxk,mk->mx", MB, T) + vb
    dL = np.einsum("mkl,ml->mk", G, T) - a
    dy = np.empty((model.n, m))
    dy[:nx] = v.T
    power = -np.einsum("mk,mk->m", T[:, p], dL[:, p]) if len(p) else np.zeros(m)
    if len(q):
        sig = model.sigma(t)                                             # (m, muscles)
        dtau = (-(model.mus_Js + model.mus_Jp) * tau + model.mus_Js * sig
                + model.mus_Jp * model.mus_K * (L[:, q] - model.mus_rest) + model.mus_K * dL[:, q])
        dy[nx:] = dtau.T
        power = power + np.sum(sig * (dtau / model.mus_K - dL[:, q]), axis=1)
    J = None
    if jacobian:
        f = (np.einsum("mxk,mk->mx", _directions(model, e), T) + Fb.reshape(m, nx))
        H = bend_hessian(model, xs) if len(model.bend_spheres) else None
        J = np.empty((m, model.n, model.n))
        for k in range(m):
            J[k] = _jacobian(model, x[k], e[k], L[k], T[k], M[k], MB[k], G[k], S[k],
                             f[k], v[k], None if H is None else H[k])
    return Evaluation(dy=dy, T=T, v=v, L=L, dL=dL, power=power, J=J)


def _directions(model, e: np.ndarray) -> np.ndarray:
    """``B`` (m, N d, arms) of unit vectors ``e`` (m, arms, d)."""
    m = e.shape[0]
    B = np.zeros((m, model.N, model.d, model.n_arms))
    k = np.arange(model.n_arms)
    B[:, model.pairs[:, 0], :, k] = np.swapaxes(e, 0, 1)
    B[:, model.pairs[:, 1], :, k] = -np.swapaxes(e, 0, 1)
    return B.reshape(m, model.nx, model.n_arms)


def _project(model, Jlab: np.ndarray) -> np.ndarray:
    """A (3N, 3N) lab matrix as a (N d, N d) subspace matrix."""
    if model.identity_basis:
        return Jlab
    N, Bs = model.N, model.basis
    J = Jlab.reshape(N, 3, N, 3)
    return np.einsum("ad,iajb,be->idje", Bs, J, Bs).reshape(model.nx, model.nx)


def _stiffness(model, e, L, T, H) -> sparse.csr_matrix | None:
    """``K + H`` (N d, N d), sparse: the arms' geometric stiffness at fixed tensions and the
    bends' force derivatives (module docstring); None where both vanish (a line without bends)."""
    d, pairs = model.d, model.pairs
    rows, cols, vals = [], [], []
    idx = np.arange(d)
    if d > 1:
        P = (np.eye(d) - e[:, :, None] * e[:, None, :]) * (T / L)[:, None, None]   # (arms, d, d)
        for (ra, ca, sign) in ((0, 1, 1.0), (1, 0, 1.0), (0, 0, -1.0), (1, 1, -1.0)):
            ri, ci = pairs[:, ra], pairs[:, ca]
            rows.append((ri[:, None, None] * d + idx[None, :, None]).repeat(d, axis=2))
            cols.append((ci[:, None, None] * d + idx[None, None, :]).repeat(d, axis=1))
            vals.append(sign * P)
    if H is not None:
        bs = model.bend_spheres
        for r in range(3):
            for s in range(3):
                rows.append((bs[:, r, None, None] * d + idx[None, :, None]).repeat(d, axis=2))
                cols.append((bs[:, s, None, None] * d + idx[None, None, :]).repeat(d, axis=1))
                vals.append(H[:, r, :, s, :])
    if not rows:
        return None
    flat = lambda parts: np.concatenate([a.ravel() for a in parts])
    return sparse.csr_matrix((flat(vals), (flat(rows), flat(cols))), shape=(model.nx, model.nx))


def _jacobian(model, x, e, L, T, M, MB, G, S, f, v, H) -> np.ndarray:
    """The (n, n) Jacobian at one time point (module docstring)."""
    N, d, nx, na, n = model.N, model.d, model.nx, model.n_arms, model.n
    pi, pj = model.pairs[:, 0], model.pairs[:, 1]
    ar = np.arange(na)
    f_lab = f.reshape(N, d) @ model.basis.T
    V = _project(model, hydro.velocity_jacobian(x, model.radii, f_lab, 1.0, model.mobility))
    K = _stiffness(model, e, L, T, H)
    if K is not None:
        V = V + (K.T @ M).T                    # M K, with M symmetric: (K^T M)^T
    Vr = V.reshape(N, d, nx)
    BtV = np.einsum("kc,kcx->kx", e, Vr[pi] - Vr[pj])                    # (arms, Nd)
    vr = v.reshape(N, d)
    dv = vr[pi] - vr[pj]
    w = (dv - e * np.sum(e * dv, axis=1)[:, None]) / L[:, None]          # (v_i - v_j)^T P / L
    W = np.zeros((na, N, d))
    W[ar, pj] += w
    W[ar, pi] -= w
    Lx = np.zeros((na, N, d))                                            # dL/dx = -B^T
    Lx[ar, pj] += e
    Lx[ar, pi] -= e
    W, Lx = W.reshape(na, nx), Lx.reshape(na, nx)
    Lxp = -W - BtV                                                       # dL'/dx at fixed T
    p, s, q = model.prescribed_idx, model.spring_idx, model.muscle_idx
    Rx = np.zeros((na, nx))
    Rx[p] = Lxp[p] + model.kappa * Lx[p]
    Rx[s] = -model.spring_damping[:, None] * Lxp[s] - model.spring_stiffness[:, None] * Lx[s]
    E = np.zeros((na, len(q)))
    E[q, np.arange(len(q))] = 1.0
    sol = np.linalg.solve(S, np.concatenate([-Rx, E], axis=1))
    Tx, Tt = sol[:, :nx], sol[:, nx:]
    J = np.empty((n, n))
    J[:nx, :nx] = V + MB @ Tx
    J[:nx, nx:] = MB @ Tt
    if len(q):
        dLx = Lxp[q] + G[q] @ Tx
        dLt = G[q] @ Tt
        Kq = model.mus_K[:, None]
        J[nx:, :nx] = (model.mus_Jp * model.mus_K)[:, None] * Lx[q] + Kq * dLx
        J[nx:, nx:] = np.diag(-(model.mus_Js + model.mus_Jp)) + Kq * dLt
    return J


__all__ = ["Evaluation", "evaluate", "mobility", "lab_mobility", "check_geometry", "lab_positions",
           "bend_forces", "bend_hessian", "CHUNK_BYTES"]
