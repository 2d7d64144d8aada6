"""Vectorised damped least squares on the D-H model over many targets at once (numpy).

The batch's fallback when the compiled kernel (``ik.lm_kernel`` with numba) is
not available: one batched forward kinematics and Jacobian per iteration (the
D-H chain in structure-of-arrays layout), the step dq = J^T (J J^T + lambda^2
I)^-1 e with a per-target adaptive damping, joint limits by projection.
"""

from __future__ import annotations

import numpy as np

from drake_hyperik.arm.kinematics import dh_table

__all__ = ["lm_batch"]


def _fk_jacobian(a, ca, sa, d, qT):
    """End-effector positions (3, N) and Jacobians (n, 3, N) of configurations qT (n, N)."""
    n, N = qT.shape
    ct, st = np.cos(qT), np.sin(qT)
    x = np.zeros((3, N))
    y = np.zeros((3, N))
    z = np.zeros((3, N))
    x[0] = y[1] = z[2] = 1.0
    p = np.zeros((3, N))
    zs = np.empty((n, 3, N))
    ps = np.empty((n, 3, N))
    for i in range(n):
        zs[i] = z
        ps[i] = p
        c, s = ct[i], st[i]
        xr = c * x + s * y
        yr = c * y - s * x
        if a[i]:
            p = p + a[i] * xr
        if d[i]:
            p = p + d[i] * z
        x, y, z = xr, ca[i] * yr + sa[i] * z, ca[i] * z - sa[i] * yr
    J = np.cross(zs, p[None] - ps, axis=1)
    return p, J


def _solve_damped(J, e, lam2):
    """w = (J J^T + lam2 I)^-1 e for every column, by the closed-form symmetric 3x3 inverse."""
    a = np.einsum("nb,nb->b", J[:, 0], J[:, 0]) + lam2
    b = np.einsum("nb,nb->b", J[:, 0], J[:, 1])
    c = np.einsum("nb,nb->b", J[:, 0], J[:, 2])
    d = np.einsum("nb,nb->b", J[:, 1], J[:, 1]) + lam2
    f = np.einsum("nb,nb->b", J[:, 1], J[:, 2])
    g = np.einsum("nb,nb->b", J[:, 2], J[:, 2]) + lam2
    # Cofactors of [[a, b, c], [b, d, f], [c, f, g]].
    A00, A01, A02 = d * g - f * f, c * f - b * g, b * f - c * d
    A11, A12, A22 = a * g - c * c, b * c - a * f, a * d - b * b
    det = a * A00 + b * A01 + c * A02
    x, y, z = e
    return np.stack([A00 * x + A01 * y + A02 * z, A01 * x + A11 * y + A12 * z, A02 * x + A12 * y + A22 * z]) / det


def lm_batch(arm, P: np.ndarray, q0: np.ndarray, *, max_iterations: int = 40,
             converge_m: float = 1e-15) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped least squares on all targets at once.

    Args:
        arm: The arm.
        P: Targets, shape (N, 3), metres.
        q0: Start configurations, shape (N, n).

    Returns:
        ``(q, err, iterations)``: final joints (N, n), D-H position errors (N,),
        and iterations used per target.
    """
    a, alpha, d = dh_table(arm)
    ca, sa = np.cos(alpha), np.sin(alpha)
    lo, hi = arm.q_lower[:, None], arm.q_upper[:, None]
    qT = np.array(q0, dtype=float).T.copy()
    PT = np.asarray(P, dtype=float).T
    p, J = _fk_jacobian(a, ca, sa, d, qT)
    e = PT - p
    err = np.sqrt(np.sum(e * e, axis=0))
    lam = np.full(len(err), 1e-3 * max(arm.reach_m, 1e-3))
    iters = np.zeros(len(err), dtype=int)
    for _ in range(max_iterations):
        act = np.flatnonzero(err > converge_m)
        if not len(act):
            break
        iters[act] += 1
        Ja, ea, la = J[:, :, act], e[:, act], lam[act]
        w = _solve_damped(Ja, ea, la**2)
        dq = np.einsum("nib,ib->nb", Ja, w)
        qn = np.clip(qT[:, act] + dq, lo, hi)
        pn, Jn = _fk_jacobian(a, ca, sa, d, qn)
        en = PT[:, act] - pn
        errn = np.sqrt(np.sum(en * en, axis=0))
        better = errn < err[act]
        good, bad = act[better], act[~better]
        qT[:, good] = qn[:, better]
        J[:, :, good] = Jn[:, :, better]
        e[:, good] = en[:, better]
        err[good] = errn[better]
        lam[good] *= 0.3
        lam[bad] *= 10.0
    return qT.T.copy(), err, iters
