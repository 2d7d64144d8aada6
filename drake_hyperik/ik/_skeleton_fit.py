"""A chain's skeleton fitted to given points, and the bends its joints allow: compiled.

``fit_points`` moves chain positions so that the skeleton points
(``scene._point_kernel.skeleton_walk``: the joint centres and the tool point)
from a given index to the tool lie on given points: damped least squares
(Levenberg-Marquardt) on the stacked point residuals, each point's Jacobian
column a x (x - o) per revolute axis moving it, a per prismatic one, solved in
the residuals' space (``ik._chain_kernel.cholesky_solve``); a step is kept when
it lowers the residual, the damping grows tenfold otherwise (at most
``FIT_RAISES`` times per iteration), and the limits are kept by clamping.  It
stops within ``FIT_TOLERANCE_M``, after ``FIT_ITERATIONS``, or after ``FIT_SLOW``
iterations in a row that each keep more than ``FIT_GAIN`` of the residual.

``bend_limits`` tells how far the chain can bend at each skeleton point (the
least cosine between its two links over seeded configurations within the
limits).  Used by ``ik._clutter_thread``; nothing here decides success.

One source, two backends, as ``ik._chain_kernel``.
"""

from __future__ import annotations

import math
import os

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
import drake_hyperik.scene._point_kernel as point_kernel

# Configurations sampled for the bends the joints allow, and the slack on their least cosine.
BEND_SAMPLES = 4000
BEND_SLACK = 0.05
# Iterations of one threaded fit, and the damping raises of one before it stops.
FIT_ITERATIONS = 20
FIT_RAISES = 4
# A fit stops after FIT_SLOW iterations in a row that each leave more than FIT_GAIN of the residual.
FIT_SLOW = 2
FIT_GAIN = 0.8
# A fit this close to the laid points (m, root of the summed squares) is done: LM takes the tool onto the target.
FIT_TOLERANCE_M = 5e-4

_walk = point_kernel.skeleton_walk
_cholesky_solve = chain_kernel.cholesky_solve


def fit_points(geom, skel, limits, q, C, aw, ow, points, low, J, A, y, iterations, raises, tol2):
    """Damped least squares of skeleton points ``low``...S of chain positions ``q`` (in place) onto ``points``.

    The limits are kept by clamping each step; the residual |C - points|^2 (m^2) left is returned.
    """
    S = C.shape[0] - 1
    rows = 3 * (S - low + 1)
    n = q.shape[0]
    m = aw.shape[0]
    qn = np.empty(n)
    _walk(geom, skel, q, C, aw, ow)
    cost = 0.0
    for s in range(low, S + 1):
        for d in range(3):
            cost += (C[s, d] - points[s, d]) ** 2
    mu = 1e-3
    slow = 0
    for _ in range(iterations):
        if cost <= tol2 or slow >= FIT_SLOW:
            break
        before = cost
        for r in range(rows):
            for c in range(n):
                J[r, c] = 0.0
        trace = 0.0
        for s in range(low, S + 1):
            r0 = 3 * (s - low)
            y[r0], y[r0 + 1], y[r0 + 2] = points[s, 0] - C[s, 0], points[s, 1] - C[s, 1], points[s, 2] - C[s, 2]
            last = m - 1 if s == S else skel[s]
            for i in range(last + 1):
                col = int(geom[i, 1])
                if geom[i, 0] == 0.0:
                    rx, ry, rz = C[s, 0] - ow[i, 0], C[s, 1] - ow[i, 1], C[s, 2] - ow[i, 2]
                    jx = aw[i, 1] * rz - aw[i, 2] * ry
                    jy = aw[i, 2] * rx - aw[i, 0] * rz
                    jz = aw[i, 0] * ry - aw[i, 1] * rx
                else:
                    jx, jy, jz = aw[i, 0], aw[i, 1], aw[i, 2]
                J[r0, col] += jx
                J[r0 + 1, col] += jy
                J[r0 + 2, col] += jz
                trace += jx * jx + jy * jy + jz * jz
        e = y[:rows].copy()
        improved = False
        for _ in range(raises):
            lam = mu * trace / rows + 1e-300
            for a in range(rows):
                for b in range(a + 1):
                    v = 0.0
                    for c in range(n):
                        v += J[a, c] * J[b, c]
                    A[a, b] = v
                    A[b, a] = v
                A[a, a] += lam
                y[a] = e[a]
            if not _cholesky_solve(A, y, rows):
                mu *= 10.0
                continue
            for c in range(n):
                v = 0.0
                for r in range(rows):
                    v += J[r, c] * y[r]
                qn[c] = min(max(q[c] + v, limits[0, c]), limits[1, c])
            _walk(geom, skel, qn, C, aw, ow)
            cost_n = 0.0
            for s in range(low, S + 1):
                for d in range(3):
                    cost_n += (C[s, d] - points[s, d]) ** 2
            if cost_n < cost:
                for c in range(n):
                    q[c] = qn[c]
                cost = cost_n
                mu = max(mu / 10.0, 1e-9)
                improved = True
                break
            mu *= 10.0
        if not improved:
            break
        slow = slow + 1 if cost > FIT_GAIN * before else 0
    _walk(geom, skel, q, C, aw, ow)
    return cost


if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA") and chain_kernel.BACKEND == "numba":
    import numba

    fit_points = numba.njit(cache=True, nogil=True)(fit_points)


def bend_limits(arm, s0: int, samples: int = BEND_SAMPLES) -> tuple[np.ndarray, np.ndarray]:
    """``(cosmin, base)``: per skeleton point the least cosine between its two links over seeded configurations within the limits, and the fixed link into the shoulder (unit; zero when none).

    The joints' limits bound how far the chain bends at each point; the least
    cosine seen over ``samples`` uniform configurations (seed 0), less
    ``BEND_SLACK``, is the bend a laid skeleton may ask (-1 where a joint
    turns freely).
    """
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -math.pi)
    hi = np.where(np.isfinite(arm.q_upper), arm.q_upper, math.pi)
    C = arm.joint_centres(lo + (hi - lo) * rng.random((samples, arm.num_positions)))
    V = np.diff(C, axis=1)
    norms = np.linalg.norm(V, axis=2, keepdims=True)
    U = np.divide(V, norms, out=np.zeros_like(V), where=norms > 0)
    S = C.shape[1] - 1
    cosmin = np.full(S + 1, -1.0)
    cos = np.sum(U[:, :-1] * U[:, 1:], axis=2)  # (samples, S - 1): the bend at points 1 ... S - 1
    cosmin[1:S] = np.maximum(np.min(cos, axis=0) - BEND_SLACK, -1.0)
    base = np.zeros(3)
    if s0 >= 1 and np.all(norms[:, s0 - 1] > 0):
        base = U[0, s0 - 1].copy()
    return cosmin, base
