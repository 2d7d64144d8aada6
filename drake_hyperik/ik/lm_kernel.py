"""The inner loop of the fast solvers: D-H forward kinematics, Jacobian and damped least squares.

One source, two backends.  The functions below use only scalar floats, loops
and indexing, so they run as plain Python on lists (the fallback: no extra
dependency) and, when numba is installed, are compiled unchanged by
``numba.njit`` to run on numpy arrays.  numba earns its place here: plain
Python pays ~0.1 us per float operation and one Levenberg-Marquardt iteration
of the 9-DOF arm is ~400 of them (~40 us; ~300 us at 65 DOF), while the
compiled loop does the whole solve in a few microseconds, so the per-call cost
becomes the Python wrapper and the one Drake verification.  Set the environment
variable ``DRAKE_HYPERIK_NO_NUMBA=1`` to force the fallback.

The maths (standard D-H, Table 1; Eq. (1)-(2) chained):
``R_i = R_{i-1} Rz(theta_i) Rx(alpha_i)``,
``p_i = p_{i-1} + R_{i-1} (a_i cos theta_i, a_i sin theta_i, d_i)``, and the
position Jacobian column ``J_i = z_{i-1} x (p_E - p_{i-1})``.  The step is
``dq = J^T (J J^T + lambda^2 I)^-1 e`` (closed-form symmetric 3x3 inverse),
accepted when it lowers |e| (then lambda^2 shrinks tenfold) and otherwise
rejected (lambda^2 grows tenfold); joint limits by clamping (projection).
"""

from __future__ import annotations

import os
from math import cos, sin

__all__ = ["BACKEND", "fk_jacobian", "lm_solve", "lm_run", "lm_many"]


def fk_jacobian(n, a, d, ca, sa, q, scratch, J):
    """End-effector position and J J^T of the D-H chain at ``q``; fills ``J`` (3 x n).

    ``scratch`` is a 6 x n buffer (joint axes z_{i-1} and origins p_{i-1}).

    Long on purpose: a numba kernel whose two loops (forward pass, Jacobian
    columns with J J^T accumulated) must stay in one compiled function, on
    scalars and preallocated buffers, for the inner loop to stay allocation-free
    and inlined; split into helpers it would pass arrays across calls.

    Returns:
        ``(px, py, pz, m00, m01, m02, m11, m12, m22)``: p_E and the upper
        triangle of J J^T.
    """
    zx, zy, zz, ox, oy, oz = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4], scratch[5]
    x0, x1, x2 = 1.0, 0.0, 0.0
    y0, y1, y2 = 0.0, 1.0, 0.0
    z0, z1, z2 = 0.0, 0.0, 1.0
    p0, p1, p2 = 0.0, 0.0, 0.0
    for i in range(n):
        zx[i] = z0
        zy[i] = z1
        zz[i] = z2
        ox[i] = p0
        oy[i] = p1
        oz[i] = p2
        c = cos(q[i])
        s = sin(q[i])
        # Rz(theta): the new x and y.
        u0 = c * x0 + s * y0
        u1 = c * x1 + s * y1
        u2 = c * x2 + s * y2
        v0 = c * y0 - s * x0
        v1 = c * y1 - s * x1
        v2 = c * y2 - s * x2
        # The branches skip the zero terms of Table 1 (most a, d and cos(alpha) are 0);
        # they give bit-identical results and halve the plain-Python cost.
        ai = a[i]
        if ai != 0.0:
            p0 += ai * u0
            p1 += ai * u1
            p2 += ai * u2
        di = d[i]
        if di != 0.0:
            p0 += di * z0
            p1 += di * z1
            p2 += di * z2
        # Rx(alpha): the new y and z.
        cai = ca[i]
        sai = sa[i]
        x0, x1, x2 = u0, u1, u2
        if cai == 0.0:
            y0, y1, y2, z0, z1, z2 = sai * z0, sai * z1, sai * z2, -sai * v0, -sai * v1, -sai * v2
        elif sai == 0.0:
            y0, y1, y2, z0, z1, z2 = cai * v0, cai * v1, cai * v2, cai * z0, cai * z1, cai * z2
        else:
            y0, y1, y2, z0, z1, z2 = (cai * v0 + sai * z0, cai * v1 + sai * z1, cai * v2 + sai * z2,
                                      cai * z0 - sai * v0, cai * z1 - sai * v1, cai * z2 - sai * v2)
    jx, jy, jz = J[0], J[1], J[2]
    m00 = m01 = m02 = m11 = m12 = m22 = 0.0
    for i in range(n):
        r0 = p0 - ox[i]
        r1 = p1 - oy[i]
        r2 = p2 - oz[i]
        c0 = zy[i] * r2 - zz[i] * r1
        c1 = zz[i] * r0 - zx[i] * r2
        c2 = zx[i] * r1 - zy[i] * r0
        jx[i] = c0
        jy[i] = c1
        jz[i] = c2
        m00 += c0 * c0
        m01 += c0 * c1
        m02 += c0 * c2
        m11 += c1 * c1
        m12 += c1 * c2
        m22 += c2 * c2
    return p0, p1, p2, m00, m01, m02, m11, m12, m22


def lm_solve(n, a, d, ca, sa, lo, hi, limited, t0, t1, t2, q, qn, scratch, Ja, Jb,
             max_iterations, converge2, lam2, lam2_min, lam2_max):
    """Levenberg-Marquardt from ``q`` towards the target (t0, t1, t2); the answer is left in ``q``.

    Args:
        limited: Clamp to ``[lo, hi]`` after every step.
        qn, scratch, Ja, Jb: Work buffers (n; 6 x n; 3 x n; 3 x n).
        max_iterations: Steps tried (accepted or rejected).
        converge2: Stop when |e|^2 is at most this (m^2).
        lam2, lam2_min, lam2_max: Initial, smallest and largest damping lambda^2
            (m^2); the loop gives up (a local minimum) when it would exceed
            ``lam2_max``.

    Returns:
        ``(err2, iterations)``: the final squared error |e|^2 (m^2) and the
        steps tried.

    Long on purpose: one numba loop (step, clamp, accept or reject, damping
    update) that must stay in one compiled function on scalars and the given
    buffers; its pieces share a dozen scalars, which helpers would pass back
    and forth on every iteration.
    """
    p0, p1, p2, m00, m01, m02, m11, m12, m22 = fk_jacobian(n, a, d, ca, sa, q, scratch, Ja)
    e0 = t0 - p0
    e1 = t1 - p1
    e2 = t2 - p2
    err2 = e0 * e0 + e1 * e1 + e2 * e2
    qa = q
    qb = qn
    swapped = 0
    it = 0
    while it < max_iterations and err2 > converge2:
        it += 1
        d00 = m00 + lam2
        d11 = m11 + lam2
        d22 = m22 + lam2
        c00 = d11 * d22 - m12 * m12
        c01 = m02 * m12 - m01 * d22
        c02 = m01 * m12 - m02 * d11
        c11 = d00 * d22 - m02 * m02
        c12 = m01 * m02 - d00 * m12
        c22 = d00 * d11 - m01 * m01
        inv = 1.0 / (d00 * c00 + m01 * c01 + m02 * c02)
        w0 = (c00 * e0 + c01 * e1 + c02 * e2) * inv
        w1 = (c01 * e0 + c11 * e1 + c12 * e2) * inv
        w2 = (c02 * e0 + c12 * e1 + c22 * e2) * inv
        jx, jy, jz = Ja[0], Ja[1], Ja[2]
        for i in range(n):
            v = qa[i] + jx[i] * w0 + jy[i] * w1 + jz[i] * w2
            if limited:
                if v < lo[i]:
                    v = lo[i]
                elif v > hi[i]:
                    v = hi[i]
            qb[i] = v
        r = fk_jacobian(n, a, d, ca, sa, qb, scratch, Jb)
        f0 = t0 - r[0]
        f1 = t1 - r[1]
        f2 = t2 - r[2]
        errn = f0 * f0 + f1 * f1 + f2 * f2
        if errn < err2:
            qa, qb = qb, qa
            Ja, Jb = Jb, Ja
            swapped = 1 - swapped
            m00, m01, m02, m11, m12, m22 = r[3], r[4], r[5], r[6], r[7], r[8]
            e0, e1, e2, err2 = f0, f1, f2, errn
            lam2 = max(lam2 * 0.1, lam2_min)
        else:
            lam2 *= 10.0
            if lam2 > lam2_max:
                break
    if swapped:
        for i in range(n):
            qb[i] = qa[i]  # qb is the caller's q again
    return err2, it


def lm_run(n, tables, limited, t0, t1, t2, q, work, max_iterations, converge2, lam2, lam2_min, lam2_max):
    """``lm_solve`` with its arrays packed, so a compiled call has few arguments to dispatch.

    ``tables`` rows: a, d, cos(alpha), sin(alpha), lower, upper limits (6 x n);
    ``work`` rows: qn, scratch (6), Ja (3), Jb (3) (13 x n).
    """
    return lm_solve(n, tables[0], tables[1], tables[2], tables[3], tables[4], tables[5], limited,
                    t0, t1, t2, q, work[0], work[1:7], work[7:10], work[10:13],
                    max_iterations, converge2, lam2, lam2_min, lam2_max)


def lm_many(n, tables, limited, P, Q, err2, iters, work, max_iterations, converge2, lam2, lam2_min, lam2_max):
    """``lm_run`` for every row: targets ``P`` (N x 3), starts/answers ``Q`` (N x n) in place.

    Fills ``err2`` and ``iters`` (N,); compiled, this is the batch path (each
    target stops as soon as it converges, with no per-target Python cost).
    """
    for k in range(P.shape[0]):
        e, it = lm_run(n, tables, limited, P[k, 0], P[k, 1], P[k, 2], Q[k], work,
                       max_iterations, converge2, lam2, lam2_min, lam2_max)
        err2[k] = e
        iters[k] = it


BACKEND = "python"
"""``numba`` when the kernel is compiled, else ``python``."""

if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA"):
    try:
        import numba
    except ImportError:  # the plain-Python fallback stays in place
        numba = None
    if numba is not None:
        _jit = numba.njit(cache=True, nogil=True)
        fk_jacobian = _jit(fk_jacobian)
        lm_solve = _jit(lm_solve)
        lm_run = _jit(lm_run)
        lm_many = _jit(lm_many)
        BACKEND = "numba"
