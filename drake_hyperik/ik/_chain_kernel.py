"""Levenberg-Marquardt over any serial chain: forward kinematics, Jacobian and a box-constrained step.

The chain is a :class:`~drake_hyperik.arm._chain.KinematicChain` packed into
flat arrays (``ik._packed_chain.pack_chain``): per axis its kind, q column, unit axis and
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
from math import sqrt

from drake_hyperik.ik._chain_fk import NO_REFCOUNTS, fk_jacobian, residual, rotation_log  # noqa: F401 -- the kernel's FK, as chain_kernel.fk_jacobian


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


def _solve3(m00, m01, m02, m11, m12, m22, lam2, e):
    """``(ok, y)`` of (M + lam2 I) y = e for the symmetric 3x3 M (its upper entries) in closed form; ok False if singular."""
    m00, m11, m22 = m00 + lam2, m11 + lam2, m22 + lam2
    c00 = m11 * m22 - m12 * m12
    c01 = m02 * m12 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    c11 = m00 * m22 - m02 * m02
    c12 = m01 * m02 - m00 * m12
    c22 = m00 * m11 - m01 * m01
    det = m00 * c00 + m01 * c01 + m02 * c02
    if not det > 0.0:
        return False, 0.0, 0.0, 0.0
    inv = 1.0 / det
    e0, e1, e2 = e[0], e[1], e[2]
    return (
        True,
        (c00 * e0 + c01 * e1 + c02 * e2) * inv,
        (c01 * e0 + c11 * e1 + c12 * e2) * inv,
        (c02 * e0 + c12 * e1 + c22 * e2) * inv,
    )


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
        ok, y0, y1, y2 = _solve3(m00, m01, m02, m11, m12, m22, lam2, e)
        if not ok:
            return False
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


def _box_step_position(J, e, lam2, q, lo, hi, free, A, y, dq):
    """``box_step`` for a position target, fused: ``damped_step``'s closed-form 3x3 and the drop test in one pass.

    The same arithmetic in the same order as ``damped_step`` (bit-identical
    steps); fewer than 3 free columns go to ``damped_step``'s general branch.
    """
    n = q.shape[0]
    for _ in range(n + 1):
        nf = 0
        m00 = m01 = m02 = m11 = m12 = m22 = 0.0
        for c in range(n):
            if free[c] != 0.0:
                nf += 1
                j0, j1, j2 = J[0, c], J[1, c], J[2, c]
                m00 += j0 * j0
                m01 += j0 * j1
                m02 += j0 * j2
                m11 += j1 * j1
                m12 += j1 * j2
                m22 += j2 * j2
        dropped = False
        if nf < 3:
            if not damped_step(J, e, 3, lam2, free, A, y, dq):
                return False
            for c in range(n):
                if free[c] != 0.0 and ((q[c] <= lo[c] and dq[c] < 0.0) or (q[c] >= hi[c] and dq[c] > 0.0)):
                    free[c] = 0.0
                    dq[c] = 0.0
                    dropped = True
        else:
            ok, y0, y1, y2 = _solve3(m00, m01, m02, m11, m12, m22, lam2, e)
            if not ok:
                return False
            for c in range(n):
                d = 0.0
                if free[c] != 0.0:
                    d = J[0, c] * y0 + J[1, c] * y1 + J[2, c] * y2
                    if (q[c] <= lo[c] and d < 0.0) or (q[c] >= hi[c] and d > 0.0):
                        free[c] = 0.0
                        d = 0.0
                        dropped = True
                dq[c] = d
        if not dropped:
            break
    return True


def box_step(J, e, mode, lam2, q, lo, hi, free, A, y, dq):
    """The projected LM step: columns at a limit whose step leaves the box are dropped, then recomputed.

    Columns with equal limits never move.  Returns False if the damped system is singular.
    """
    n = q.shape[0]
    for c in range(n):
        free[c] = 1.0 if lo[c] < hi[c] else 0.0
    if mode == 3:
        return _box_step_position(J, e, lam2, q, lo, hi, free, A, y, dq)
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


def work_views(work, n, m):
    """``lm_solve``'s scratch arrays in ``work`` (``ik._packed_chain.work_buffer`` of n columns, m axes).

    Returns ``(qn, Ja, Jb, aw, ow, A, y, dq, free, e, f, pose)``.  Made once
    per batch, not per solve: each view costs numba two atomic reference counts.
    """
    k = max(6, n)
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
    return qn, Ja, Jb, aw, ow, A, y, dq, free, e, f, pose


def lm_core(
    geom, lo, hi, mode, target, w, q, views, max_iterations, converge_p2, converge_r2, lam2, lam2_min, lam2_max
):
    """``lm_solve`` on the limits ``lo``, ``hi`` and the scratch arrays ``views`` (``work_views``)."""
    n = q.shape[0]
    qn, Ja, Jb, aw, ow, A, y, dq, free, e, f, pose = views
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


def lm_solve(
    geom, limits, mode, target, w, q, work, max_iterations, converge_p2, converge_r2, lam2, lam2_min, lam2_max
):
    """Levenberg-Marquardt from ``q`` (in the box) towards ``target``; the answer is left in ``q``.

    Args:
        geom, limits: The packed chain (``ik._packed_chain.pack_chain``).
        mode: 3 for a position target, 6 for a pose.
        target: (3,) position P, or (12,) P then R_WT row-major for a pose.
        w: Orientation weight (m/rad), mode 6.
        q: Chain start (n,), overwritten with the answer.
        work: ``ik._packed_chain.work_buffer`` of this chain.
        max_iterations: Steps tried (accepted or rejected).
        converge_p2, converge_r2: Stop when |e_p|^2 <= converge_p2 (m^2) and
            |e_R|^2 <= converge_r2 (rad^2).
        lam2, lam2_min, lam2_max: Initial, smallest and largest damping (m^2).

    Returns:
        ``(|e_p|^2, |e_R|^2, steps)`` at the answer (|e_R|^2 = 0 in mode 3).
    """
    return lm_core(
        geom,
        limits[0],
        limits[1],
        mode,
        target,
        w,
        q,
        work_views(work, q.shape[0], geom.shape[0] - 1),
        max_iterations,
        converge_p2,
        converge_r2,
        lam2,
        lam2_min,
        lam2_max,
    )


def lm_run(geom, limits, target, q, work, settings):
    """``lm_solve`` with its scalars packed, so a compiled call has few arguments to dispatch.

    ``settings``: mode, w, max_iterations, converge_p2, converge_r2, lam2,
    lam2_min, lam2_max (``ik._packed_chain.kernel_settings``).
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


def lm_run_views(geom, lo, hi, target, q, views, settings):
    """``lm_run`` on the scratch arrays ``views`` of ``work_views`` (many solves, the views made once)."""
    return lm_core(
        geom,
        lo,
        hi,
        int(settings[0]),
        target,
        settings[1],
        q,
        views,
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
    views = work_views(work, Q.shape[1], geom.shape[0] - 1)
    lo, hi = limits[0], limits[1]
    for k in range(targets.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = lm_core(
            geom,
            lo,
            hi,
            mode,
            targets[k],
            w,
            Q[k],
            views,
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
        # Why a step once cost ~1.6 us, not ~0.3: each compiled call increfs and decrefs every array
        # argument (``NO_REFCOUNTS``), and each view made per solve costs two more.  So every function
        # here is compiled without reference counting, each once (callers in other modules call them
        # as they are, nothing inlined into them: the cold compile stays as it was), and the scratch
        # views are made once per batch (``work_views``, inlined into the entry points, whose bodies
        # then hold them without counts).  The same arithmetic: bit-identical answers.
        _jit = numba.njit(**NO_REFCOUNTS)
        cholesky_solve = _jit(cholesky_solve)
        _solve3 = _jit(_solve3)
        damped_step = _jit(damped_step)
        _box_step_position = _jit(_box_step_position)
        box_step = _jit(box_step)
        work_views = numba.njit(cache=True, nogil=True, inline="always")(work_views)  # returns views: inlined
        lm_core = _jit(lm_core)
        lm_solve = _jit(lm_solve)
        lm_run_views = _jit(lm_run_views)
        lm_run = _jit(lm_run)
        lm_many = _jit(lm_many)
        BACKEND = "numba"
