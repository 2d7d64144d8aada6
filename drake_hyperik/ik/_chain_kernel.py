"""Levenberg-Marquardt over any serial chain: forward kinematics, Jacobian and a box-constrained step.

The chain is a :class:`~drake_hyperik.arm._chain.KinematicChain` packed into
flat arrays (``ik._fast.pack_chain``): per axis its kind, q column, unit axis and
the fixed transform (R_before, p_before) from the previous axis frame; a last
row holds the tool transform (R_tip, p_tip).  One pass base -> tip
accumulates the world rotation R and position p,

    p <- p + R p_before,  R <- R R_before,  a_k = R axis_k,  o_k = p,
    revolute: R <- R Rot(axis_k, q_k) (Rodrigues);  prismatic: p <- p + a_k q_k,

and the geometric Jacobian of the tool point is column k = a_k x (p_E - o_k)
(revolute) or a_k (prismatic) in the translational rows, a_k or 0 in the
rotational rows.

Targets are positions (3 residuals, e = P - p_E) or poses (6 residuals, the
orientation error e_R = log(R_WT R_WE^T), the world-frame rotation vector,
weighted by ``w`` metres per radian so that one cost |e_p|^2 + w^2 |e_R|^2
mixes both).  The step is damped least squares

    dq = J_F^T (J_F J_F^T + lambda^2 I)^-1 e   (or (J_F^T J_F + lambda^2 I)^-1 J_F^T e
                                                when fewer free columns than residuals)

over the free columns F: a column at a joint limit whose step points out of
the box is dropped and the step recomputed (a projected, active-set LM step),
the step is then projected onto the box.  Limits are thus kept inside the
iteration; columns without limits are free, columns with equal limits never
move.  A step is accepted when it lowers the cost (lambda^2 shrinks tenfold),
otherwise rejected (lambda^2 grows tenfold, and the solve gives up past
``lam2_max``): the damping scheme of the former D-H kernel, relative to the chain's
length squared (:func:`damping`).

One source, two backends: compiled by ``numba.njit``
when numba is installed, else the same functions run as plain Python on numpy
arrays (slow: ~1 ms per solve; ``DRAKE_HYPERIK_NO_NUMBA=1`` forces it).
"""

from __future__ import annotations

import os
from math import atan2, cos, sin, sqrt


def fk_jacobian(geom, q, mode, w, J, aw, ow, pose):
    """Tool pose and Jacobian of the packed chain at ``q``.

    Args:
        geom: The packed chain (``ik._fast.pack_chain``).
        q: Chain positions (n,).
        mode: 3 (position rows only) or 6 (also the rotational rows, times ``w``).
        w: Orientation weight (m/rad) of the rotational rows.
        J: (6, n), filled (rows 0-2 translational; 3-5 rotational times ``w`` if mode 6).
        aw, ow: (3, m) scratch: each axis' world direction and origin.
        pose: (12,), filled with p_E (3) and R_WE (9, row-major).

    Long on purpose: one compiled pass on scalars (the rotation and position
    accumulated in 12 locals), which helpers would pass back and forth per axis.
    """
    m = geom.shape[0] - 1
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    p0 = p1 = p2 = 0.0
    for k in range(m + 1):
        g = geom[k]
        b0, b1, b2 = g[14], g[15], g[16]
        p0 += r00 * b0 + r01 * b1 + r02 * b2
        p1 += r10 * b0 + r11 * b1 + r12 * b2
        p2 += r20 * b0 + r21 * b1 + r22 * b2
        if g[17] == 0.0:  # R <- R R_before
            s00, s01, s02, s10, s11, s12, s20, s21, s22 = g[5], g[6], g[7], g[8], g[9], g[10], g[11], g[12], g[13]
            r00, r01, r02 = (
                r00 * s00 + r01 * s10 + r02 * s20,
                r00 * s01 + r01 * s11 + r02 * s21,
                r00 * s02 + r01 * s12 + r02 * s22,
            )
            r10, r11, r12 = (
                r10 * s00 + r11 * s10 + r12 * s20,
                r10 * s01 + r11 * s11 + r12 * s21,
                r10 * s02 + r11 * s12 + r12 * s22,
            )
            r20, r21, r22 = (
                r20 * s00 + r21 * s10 + r22 * s20,
                r20 * s01 + r21 * s11 + r22 * s21,
                r20 * s02 + r21 * s12 + r22 * s22,
            )
        if k == m:
            break
        a0, a1, a2 = g[2], g[3], g[4]
        w0 = r00 * a0 + r01 * a1 + r02 * a2
        w1 = r10 * a0 + r11 * a1 + r12 * a2
        w2 = r20 * a0 + r21 * a1 + r22 * a2
        aw[0, k], aw[1, k], aw[2, k] = w0, w1, w2
        ow[0, k], ow[1, k], ow[2, k] = p0, p1, p2
        t = q[int(g[1])]
        code = g[18]
        if g[0] == 0.0 and code != 0.0:
            # About a unit axis of the frame: two columns of R turn.
            c = cos(t)
            s = sin(t)
            if code == 3.0:
                r00, r01 = c * r00 + s * r01, c * r01 - s * r00
                r10, r11 = c * r10 + s * r11, c * r11 - s * r10
                r20, r21 = c * r20 + s * r21, c * r21 - s * r20
            elif code == 1.0:
                r01, r02 = c * r01 + s * r02, c * r02 - s * r01
                r11, r12 = c * r11 + s * r12, c * r12 - s * r11
                r21, r22 = c * r21 + s * r22, c * r22 - s * r21
            else:
                r00, r02 = c * r00 - s * r02, c * r02 + s * r00
                r10, r12 = c * r10 - s * r12, c * r12 + s * r10
                r20, r22 = c * r20 - s * r22, c * r22 + s * r20
        elif g[0] == 0.0:
            # Row i of R Rot(a, t) = c r_i + s (r_i x a) + (1 - c) (r_i . a) a.
            c = cos(t)
            s = sin(t)
            v = 1.0 - c
            x0, x1, x2 = r01 * a2 - r02 * a1, r02 * a0 - r00 * a2, r00 * a1 - r01 * a0
            r00, r01, r02 = (
                c * r00 + s * x0 + v * w0 * a0,
                c * r01 + s * x1 + v * w0 * a1,
                c * r02 + s * x2 + v * w0 * a2,
            )
            x0, x1, x2 = r11 * a2 - r12 * a1, r12 * a0 - r10 * a2, r10 * a1 - r11 * a0
            r10, r11, r12 = (
                c * r10 + s * x0 + v * w1 * a0,
                c * r11 + s * x1 + v * w1 * a1,
                c * r12 + s * x2 + v * w1 * a2,
            )
            x0, x1, x2 = r21 * a2 - r22 * a1, r22 * a0 - r20 * a2, r20 * a1 - r21 * a0
            r20, r21, r22 = (
                c * r20 + s * x0 + v * w2 * a0,
                c * r21 + s * x1 + v * w2 * a1,
                c * r22 + s * x2 + v * w2 * a2,
            )
        else:
            p0 += w0 * t
            p1 += w1 * t
            p2 += w2 * t
    pose[0], pose[1], pose[2] = p0, p1, p2
    pose[3], pose[4], pose[5], pose[6], pose[7], pose[8] = r00, r01, r02, r10, r11, r12
    pose[9], pose[10], pose[11] = r20, r21, r22
    for k in range(m):
        c = int(geom[k, 1])
        w0, w1, w2 = aw[0, k], aw[1, k], aw[2, k]
        if geom[k, 0] == 0.0:
            d0, d1, d2 = p0 - ow[0, k], p1 - ow[1, k], p2 - ow[2, k]
            J[0, c] = w1 * d2 - w2 * d1
            J[1, c] = w2 * d0 - w0 * d2
            J[2, c] = w0 * d1 - w1 * d0
            if mode == 6:
                J[3, c], J[4, c], J[5, c] = w * w0, w * w1, w * w2
        else:
            J[0, c], J[1, c], J[2, c] = w0, w1, w2
            if mode == 6:
                J[3, c], J[4, c], J[5, c] = 0.0, 0.0, 0.0


def rotation_log(m00, m01, m02, m10, m11, m12, m20, m21, m22):
    """The rotation vector (3 floats, rad) of a rotation matrix: log(M), also near a half turn."""
    v0 = 0.5 * (m21 - m12)
    v1 = 0.5 * (m02 - m20)
    v2 = 0.5 * (m10 - m01)
    s = sqrt(v0 * v0 + v1 * v1 + v2 * v2)  # sin(angle)
    c = 0.5 * (m00 + m11 + m22 - 1.0)  # cos(angle)
    angle = atan2(s, c)
    if c > -0.9:
        f = angle / s if s > 1e-300 else 1.0
        return f * v0, f * v1, f * v2
    # Near a half turn: the axis from the symmetric part (M + M^T)/2 = c I + (1 - c) k k^T.
    v = 1.0 - c
    d0, d1, d2 = (m00 - c) / v, (m11 - c) / v, (m22 - c) / v
    if d0 >= d1 and d0 >= d2:
        k0 = sqrt(max(d0, 0.0))
        k1 = 0.5 * (m01 + m10) / (v * k0)
        k2 = 0.5 * (m02 + m20) / (v * k0)
    elif d1 >= d2:
        k1 = sqrt(max(d1, 0.0))
        k0 = 0.5 * (m01 + m10) / (v * k1)
        k2 = 0.5 * (m12 + m21) / (v * k1)
    else:
        k2 = sqrt(max(d2, 0.0))
        k0 = 0.5 * (m02 + m20) / (v * k2)
        k1 = 0.5 * (m12 + m21) / (v * k2)
    if k0 * v0 + k1 * v1 + k2 * v2 < 0.0:
        k0, k1, k2 = -k0, -k1, -k2
    nk = sqrt(k0 * k0 + k1 * k1 + k2 * k2)
    return angle * k0 / nk, angle * k1 / nk, angle * k2 / nk


def residual(pose, target, mode, w, e):
    """Fill ``e`` (6,) with P - p_E and w log(R_WT R_WE^T): ``(cost, |e_p|^2, |e_R|^2)``."""
    e0 = target[0] - pose[0]
    e1 = target[1] - pose[1]
    e2 = target[2] - pose[2]
    e[0], e[1], e[2] = e0, e1, e2
    ep2 = e0 * e0 + e1 * e1 + e2 * e2
    if mode != 6:
        return ep2, ep2, 0.0
    # M = R_WT R_WE^T: M_ij = sum_k T_ik E_jk.
    t = target
    m00 = t[3] * pose[3] + t[4] * pose[4] + t[5] * pose[5]
    m01 = t[3] * pose[6] + t[4] * pose[7] + t[5] * pose[8]
    m02 = t[3] * pose[9] + t[4] * pose[10] + t[5] * pose[11]
    m10 = t[6] * pose[3] + t[7] * pose[4] + t[8] * pose[5]
    m11 = t[6] * pose[6] + t[7] * pose[7] + t[8] * pose[8]
    m12 = t[6] * pose[9] + t[7] * pose[10] + t[8] * pose[11]
    m20 = t[9] * pose[3] + t[10] * pose[4] + t[11] * pose[5]
    m21 = t[9] * pose[6] + t[10] * pose[7] + t[11] * pose[8]
    m22 = t[9] * pose[9] + t[10] * pose[10] + t[11] * pose[11]
    r0, r1, r2 = rotation_log(m00, m01, m02, m10, m11, m12, m20, m21, m22)
    e[3], e[4], e[5] = w * r0, w * r1, w * r2
    er2 = r0 * r0 + r1 * r1 + r2 * r2
    return ep2 + w * w * er2, ep2, er2


def cholesky_solve(A, b, k):
    """Solve A x = b in place (x in ``b``) for the leading k x k block of SPD ``A``; False if not SPD."""
    for j in range(k):
        s = A[j, j]
        for i in range(j):
            s -= A[j, i] * A[j, i]
        if not s > 0.0:
            return False
        d = sqrt(s)
        A[j, j] = d
        for r in range(j + 1, k):
            s = A[r, j]
            for i in range(j):
                s -= A[r, i] * A[j, i]
            A[r, j] = s / d
    for j in range(k):
        s = b[j]
        for i in range(j):
            s -= A[j, i] * b[i]
        b[j] = s / A[j, j]
    for j in range(k - 1, -1, -1):
        s = b[j]
        for i in range(j + 1, k):
            s -= A[i, j] * b[i]
        b[j] = s / A[j, j]
    return True


def damped_step(J, e, mode, lam2, free, A, y, dq):
    """dq (n,) = the damped least-squares step on the free columns (``free`` 1.0 / 0.0); False if singular."""
    n = dq.shape[0]
    nf = 0
    for c in range(n):
        if free[c] != 0.0:
            nf += 1
    if mode == 3 and nf >= 3:
        # One pass for J_F J_F^T, then the closed-form symmetric 3x3 inverse.
        m00 = m01 = m02 = m11 = m12 = m22 = 0.0
        for c in range(n):
            if free[c] != 0.0:
                j0, j1, j2 = J[0, c], J[1, c], J[2, c]
                m00 += j0 * j0
                m01 += j0 * j1
                m02 += j0 * j2
                m11 += j1 * j1
                m12 += j1 * j2
                m22 += j2 * j2
        m00, m11, m22 = m00 + lam2, m11 + lam2, m22 + lam2
        c00 = m11 * m22 - m12 * m12
        c01 = m02 * m12 - m01 * m22
        c02 = m01 * m12 - m02 * m11
        c11 = m00 * m22 - m02 * m02
        c12 = m01 * m02 - m00 * m12
        c22 = m00 * m11 - m01 * m01
        det = m00 * c00 + m01 * c01 + m02 * c02
        if not det > 0.0:
            return False
        inv = 1.0 / det
        e0, e1, e2 = e[0], e[1], e[2]
        y0 = (c00 * e0 + c01 * e1 + c02 * e2) * inv
        y1 = (c01 * e0 + c11 * e1 + c12 * e2) * inv
        y2 = (c02 * e0 + c12 * e1 + c22 * e2) * inv
        for c in range(n):
            dq[c] = (J[0, c] * y0 + J[1, c] * y1 + J[2, c] * y2) if free[c] != 0.0 else 0.0
        return True
    if nf >= mode:
        # dq = J_F^T (J_F J_F^T + lam2 I)^-1 e
        for i in range(mode):
            for j in range(i + 1):
                s = 0.0
                for c in range(n):
                    if free[c] != 0.0:
                        s += J[i, c] * J[j, c]
                A[i, j] = s
            A[i, i] += lam2
            y[i] = e[i]
        if not cholesky_solve(A, y, mode):
            return False
        for c in range(n):
            s = 0.0
            if free[c] != 0.0:
                for i in range(mode):
                    s += J[i, c] * y[i]
            dq[c] = s
        return True
    # Fewer free columns than residuals: dq = (J^T J + lam2 I)^-1 J^T e on the free ones.
    for a in range(n):
        for b in range(a + 1):
            s = 0.0
            if free[a] != 0.0 and free[b] != 0.0:
                for i in range(mode):
                    s += J[i, a] * J[i, b]
            A[a, b] = s
        A[a, a] += lam2 if free[a] != 0.0 else 1.0
        s = 0.0
        if free[a] != 0.0:
            for i in range(mode):
                s += J[i, a] * e[i]
        y[a] = s
    if not cholesky_solve(A, y, n):
        return False
    for c in range(n):
        dq[c] = y[c] if free[c] != 0.0 else 0.0
    return True


def box_step(J, e, mode, lam2, q, lo, hi, free, A, y, dq):
    """The projected LM step: columns at a limit whose step leaves the box are dropped, then recomputed.

    Columns with equal limits never move.  Returns False if the damped system is singular.
    """
    n = q.shape[0]
    for c in range(n):
        free[c] = 1.0 if lo[c] < hi[c] else 0.0
    for _ in range(n + 1):
        if not damped_step(J, e, mode, lam2, free, A, y, dq):
            return False
        dropped = False
        for c in range(n):
            if free[c] != 0.0 and ((q[c] <= lo[c] and dq[c] < 0.0) or (q[c] >= hi[c] and dq[c] > 0.0)):
                free[c] = 0.0
                dq[c] = 0.0
                dropped = True
        if not dropped:
            break
    return True


def lm_solve(
    geom, limits, mode, target, w, q, work, max_iterations, converge_p2, converge_r2, lam2, lam2_min, lam2_max
):
    """Levenberg-Marquardt from ``q`` (in the box) towards ``target``; the answer is left in ``q``.

    Args:
        geom, limits: The packed chain (``ik._fast.pack_chain``).
        mode: 3 for a position target, 6 for a pose.
        target: (3,) position P, or (12,) P then R_WT row-major for a pose.
        w: Orientation weight (m/rad), mode 6.
        q: Chain start (n,), overwritten with the answer.
        work: ``ik._fast.work_buffer`` of this chain.
        max_iterations: Steps tried (accepted or rejected).
        converge_p2, converge_r2: Stop when |e_p|^2 <= converge_p2 (m^2) and
            |e_R|^2 <= converge_r2 (rad^2).
        lam2, lam2_min, lam2_max: Initial, smallest and largest damping (m^2).

    Returns:
        ``(|e_p|^2, |e_R|^2, steps)`` at the answer (|e_R|^2 = 0 in mode 3).
    """
    n = q.shape[0]
    m = geom.shape[0] - 1
    k = max(6, n)
    lo, hi = limits[0], limits[1]
    o = 0
    qn = work[o : o + n]
    o += n
    Ja = work[o : o + 6 * n].reshape((6, n))
    o += 6 * n
    Jb = work[o : o + 6 * n].reshape((6, n))
    o += 6 * n
    aw = work[o : o + 3 * m].reshape((3, m))
    o += 3 * m
    ow = work[o : o + 3 * m].reshape((3, m))
    o += 3 * m
    A = work[o : o + k * k].reshape((k, k))
    o += k * k
    y = work[o : o + k]
    o += k
    dq = work[o : o + n]
    o += n
    free = work[o : o + n]
    o += n
    e = work[o : o + 6]
    f = work[o + 6 : o + 12]
    pose = work[o + 12 : o + 24]
    fk_jacobian(geom, q, mode, w, Ja, aw, ow, pose)
    cost, ep2, er2 = residual(pose, target, mode, w, e)
    it = 0
    while it < max_iterations and (ep2 > converge_p2 or er2 > converge_r2):
        it += 1
        better = False
        cost_n, ep2_n, er2_n = cost, ep2, er2
        if box_step(Ja, e, mode, lam2, q, lo, hi, free, A, y, dq):
            for c in range(n):
                v = q[c] + dq[c]
                if v < lo[c]:
                    v = lo[c]
                elif v > hi[c]:
                    v = hi[c]
                qn[c] = v
            fk_jacobian(geom, qn, mode, w, Jb, aw, ow, pose)
            cost_n, ep2_n, er2_n = residual(pose, target, mode, w, f)
            better = cost_n < cost
        if better:
            for c in range(n):
                q[c] = qn[c]
            Ja, Jb = Jb, Ja
            e, f = f, e
            cost, ep2, er2 = cost_n, ep2_n, er2_n
            lam2 = max(lam2 * 0.1, lam2_min)
        else:
            lam2 *= 10.0
            if lam2 > lam2_max:
                break
    return ep2, er2, it


def lm_run(geom, limits, target, q, work, settings):
    """``lm_solve`` with its scalars packed, so a compiled call has few arguments to dispatch.

    ``settings``: mode, w, max_iterations, converge_p2, converge_r2, lam2,
    lam2_min, lam2_max (``ik._fast.kernel_settings``).
    """
    return lm_solve(
        geom,
        limits,
        int(settings[0]),
        target,
        settings[1],
        q,
        work,
        int(settings[2]),
        settings[3],
        settings[4],
        settings[5],
        settings[6],
        settings[7],
    )


def lm_many(
    geom, limits, mode, targets, w, Q, out, work, max_iterations, converge_p2, converge_r2, lam2, lam2_min, lam2_max
):
    """``lm_solve`` for every row: ``targets`` (N, 3 or 12), starts/answers ``Q`` (N, n) in place.

    Fills ``out`` (N, 3) with |e_p|^2, |e_R|^2 and steps per target; each
    target stops as soon as it converges.
    """
    for k in range(targets.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = lm_solve(
            geom,
            limits,
            mode,
            targets[k],
            w,
            Q[k],
            work,
            max_iterations,
            converge_p2,
            converge_r2,
            lam2,
            lam2_min,
            lam2_max,
        )


BACKEND = "python"
"""``numba`` when the kernel is compiled, else ``python``."""

if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA"):
    try:
        import numba
    except ImportError:  # the plain-Python fallback stays in place
        numba = None  # type: ignore[assignment]  # the optional module's absence
    if numba is not None:
        _jit = numba.njit(cache=True, nogil=True)
        fk_jacobian = _jit(fk_jacobian)
        rotation_log = _jit(rotation_log)
        residual = _jit(residual)
        cholesky_solve = _jit(cholesky_solve)
        damped_step = _jit(damped_step)
        box_step = _jit(box_step)
        lm_solve = _jit(lm_solve)
        lm_run = _jit(lm_run)
        lm_many = _jit(lm_many)
        BACKEND = "numba"
