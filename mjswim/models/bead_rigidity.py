"""Whether a bead swimmer's arms and bends hold its shape: the rigidity check before Newton.

A swimmer whose arms leave a shape mode free (a square without a diagonal shears into a rhombus;
above a wall, where the state is in space, a straight chain bends) has no isolated periodic
orbit: nothing restores that mode, so the shape drifts along it period after period and the
collocation's Newton iterates wander until spheres meet.  :func:`free_shape_mode` finds such a
mode from the framework's rigidity matrix before Newton starts and says so in one line, with what
would hold it (an arm between the two spheres whose distance it changes most, a stiffness for a
dashpot, a bend).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import null_space

from . import bead_jacobian

#: Relative singular value below which a direction counts as free (rigidity matrix).
RIGIDITY_RTOL = 1e-9


def free_shape_mode(model, y=None) -> str | None:
    """None where every shape mode of the configuration of ``y`` (default: the file's) is
    held by something, else the one-line reason why there is no periodic orbit.

    The rigidity matrix has a row per arm that restores its length (prescribed arms through
    kappa, springs with stiffness > 0, muscles through their parallel spring; a spring of
    stiffness 0 is a dashpot: it damps its length but does not restore it), the gradient of
    its length, and per bend the gradient of its angle (near straight, where that gradient
    vanishes, the directions its energy's Hessian holds).  A shape mode is free where the
    rank of those rows is below ``d N`` less the rigid motions of each group (in its
    subspace, or in space above a wall): nothing restores it, the swimmer's shape drifts
    along it and Newton would wander."""
    y = model.start() if y is None else np.asarray(y, float)
    xd = model.positions(y)
    _, e = model.arm_geometry(xd)
    B = model.directions(e)
    keep = [k for k, arm in enumerate(model.spec.arms)
            if not (arm.kind == "spring" and arm.stiffness == 0.0)]
    rows = [-B[:, keep].T]
    if len(model.bend_spheres):
        rows.append(_bend_rows(model, xd))
    A = np.vstack(rows)
    rigid = _rigid_motions(model, xd)
    basis = null_space(np.vstack([A, rigid.T]), rcond=RIGIDITY_RTOL)
    if basis.shape[1] == 0:
        return None
    mode = basis[:, 0].reshape(model.N, model.d)
    moved = np.linalg.norm(mode, axis=1)
    spheres = [int(i) for i in np.flatnonzero(moved > 1e-6 * moved.max())]
    shown = ", ".join(map(str, spheres[:8])) + (", ..." if len(spheres) > 8 else "")
    many = "" if basis.shape[1] == 1 else f"{basis.shape[1]} such modes; "
    return (f"the arms leave a shape mode free ({many}one moves spheres {shown} and no arm or "
            "bend restores it, so the shape drifts and has no periodic orbit): "
            f"{_hold_hint(model, xd, mode, e)}")


def _hold_hint(model, xd, mode, e) -> str:
    """What would hold a free shape ``mode`` (N, d): a dashpot's stiffness, where the mode
    stretches one; else an arm between the two spheres whose distance it changes most; else
    (a bend of a straight chain changes no distance to first order) a bend."""
    arms = model.spec.arms
    stretch = np.abs(np.einsum("kc,kc->k", e, mode[model.pairs[:, 1]] - mode[model.pairs[:, 0]]))
    dashpots = [k for k, arm in enumerate(arms) if arm.kind == "spring" and arm.stiffness == 0.0]
    if dashpots and max(stretch[dashpots]) > 1e-6:
        k = max(dashpots, key=lambda j: stretch[j])
        return (f"give arms[{k}] a stiffness > 0 (a spring of stiffness 0 is a dashpot: it damps "
                "its length but does not restore it)")
    joined = {frozenset(p) for p in model.pairs.tolist()}
    best, pair = 1e-6, None
    for i in range(model.N):
        for j in range(i + 1, model.N):
            dx = xd[j] - xd[i]
            rate = abs(float((mode[j] - mode[i]) @ dx)) / float(np.linalg.norm(dx))
            if frozenset((i, j)) not in joined and rate > best:
                best, pair = rate, (i, j)
    if pair is not None:
        return f"add an arm, e.g. a diagonal between spheres {pair[0]} and {pair[1]}"
    # a bend at the middle of two arms that meet, where the mode bends them most
    best, triple = 0.0, None
    for a in range(model.n_arms):
        for b in range(a + 1, model.n_arms):
            common = set(model.pairs[a]) & set(model.pairs[b])
            if len(common) != 1:
                continue
            j = common.pop()
            i = int(sum(model.pairs[a]) - j)
            k = int(sum(model.pairs[b]) - j)
            line = xd[k] - xd[i]
            line = line / np.linalg.norm(line)
            off = mode[j] - 0.5 * (mode[i] + mode[k])
            bend = float(np.linalg.norm(off - line * float(off @ line)))
            if bend > best:
                best, triple = bend, (i, int(j), k)
    if triple is not None:
        return (f"add a bend, e.g. \"bends\": [{{\"spheres\": [{triple[0]}, {triple[1]}, "
                f"{triple[2]}], \"stiffness\": ...}}], or an arm")
    return "add an arm or a bend"


def _bend_rows(model, xd) -> np.ndarray:
    """Rows (subspace coordinates) of the directions the bends hold at ``xd`` (N, d)."""
    d = model.d
    rows = []
    H = bead_jacobian.bend_hessian(model, xd[None])[0]                # (bends, 3, d, 3, d)
    for b, (i, j, k) in enumerate(model.bend_spheres):
        u, w = xd[i] - xd[j], xd[k] - xd[j]
        lu, lw = np.linalg.norm(u), np.linalg.norm(w)
        c = float(u @ w) / (lu * lw)
        local = []
        if 1.0 - c * c > 1e-12:
            gi = (w / lw - c * u / lu) / lu
            gk = (u / lu - c * w / lw) / lw
            local.append(np.concatenate([gi, -(gi + gk), gk])[None])
        else:
            h = H[b].reshape(3 * d, 3 * d)
            h = 0.5 * (h + h.T)
            lam, vec = np.linalg.eigh(h)
            big = np.abs(lam) > 1e-9 * max(float(np.max(np.abs(lam))), 1e-300)
            local.append(vec[:, big].T)
        for r in np.vstack(local):
            row = np.zeros((model.N, d))
            row[[i, j, k]] = r.reshape(3, d)
            rows.append(row.ravel())
    return np.array(rows).reshape(-1, model.nx)


def _rigid_motions(model, xd) -> np.ndarray:
    """(N d, r): the rigid motions of each group in the subspace (above a wall, in space),
    translations and rotations about the group's centroid (those that move it)."""
    d = model.d
    e = np.eye(d)
    spins = ([np.array([[0.0, -1.0], [1.0, 0.0]])] if d == 2 else
             [np.column_stack([np.cross(e[a], e[k]) for k in range(3)]) for a in range(3)] if d == 3
             else [])      # every rigid motion, also above a wall: a shape is modulo all
    cols = []
    for members in model.spec.groups:
        g = list(members)
        for a in range(d):
            col = np.zeros((model.N, d))
            col[g] = e[a]
            cols.append(col.ravel())
        centre = xd[g].mean(axis=0)
        for S in spins:
            col = np.zeros((model.N, d))
            col[g] = (xd[g] - centre) @ S.T
            if np.max(np.abs(col)) > 1e-12:
                cols.append(col.ravel())
    return np.array(cols).T


__all__ = ["free_shape_mode", "RIGIDITY_RTOL"]
