"""Null-space push of an LM answer out of the grown boxes, the target held: compiled.

An LM answer (``ik._clutter_lm``) that reaches the target with some axis points
inside the boxes grown by the link radius and the clearance (g > 0) is often a
small motion away from a clear one.  ``push_clear`` lowers the penetration

    Phi(q) = sum over axis points x inside a grown box of depth(x)^2

(depth: the distance to the box's nearest face) by steps in the null space of
the tool point's Jacobian J_E (a redundant arm can move its links without
moving its tool): dq = (I - J_E^T (J_E J_E^T + lambda I)^-1 J_E) g with g =
sum_x J_x^T depth(x) n(x), n the outward normal of that face, J_x the point's
Jacobian (a x (x - o) per revolute axis moving it, a per prismatic one;
a point between two skeleton points takes their Jacobians' interpolation).
Each step's length (largest joint change) adapts: a step is kept when, after
LM takes the tool back onto the target (a few iterations), Phi is lower; it
halves otherwise.  The push ends when no axis point is in a grown box, the step
falls below ``MIN_STEP_RAD``, or after ``max_steps``.  The answer is only a
candidate: the caller verifies it exactly.

One source, two backends, as ``ik._chain_kernel``.
"""

from __future__ import annotations

import os

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
import drake_hyperik.scene._point_kernel as point_kernel

MIN_STEP_RAD = 2e-3
_lm_solve = chain_kernel.lm_solve
_walk = point_kernel.skeleton_walk


def penetration(geom, skel, C, aw, ow, wts, wstart, first, lo, hi, grad):
    """``(Phi, g)`` at the skeleton ``C`` just walked: Phi and the count of axis points in boxes; ``grad`` the push."""
    for c in range(grad.shape[0]):
        grad[c] = 0.0
    phi, count = 0.0, 0
    S = C.shape[0] - 1
    m = aw.shape[0]
    for k in range(first, S):
        ax, ay, az = C[k, 0], C[k, 1], C[k, 2]
        bx, by, bz = C[k + 1, 0], C[k + 1, 1], C[k + 1, 2]
        iend = skel[k + 1] if k + 1 < S else m - 1
        for b in range(lo.shape[0]):
            if (
                max(ax, bx) < lo[b, 0]
                or min(ax, bx) > hi[b, 0]
                or max(ay, by) < lo[b, 1]
                or min(ay, by) > hi[b, 1]
                or max(az, bz) < lo[b, 2]
                or min(az, bz) > hi[b, 2]
            ):
                continue
            for j in range(wstart[k], wstart[k + 1]):
                t = wts[j]
                x, y, z = ax + (bx - ax) * t, ay + (by - ay) * t, az + (bz - az) * t
                if not (lo[b, 0] <= x <= hi[b, 0] and lo[b, 1] <= y <= hi[b, 1] and lo[b, 2] <= z <= hi[b, 2]):
                    continue
                count += 1
                # The nearest face: its depth and outward normal.
                depth, nx, ny, nz = x - lo[b, 0], -1.0, 0.0, 0.0
                for d, ex, ey, ez in (
                    (hi[b, 0] - x, 1.0, 0.0, 0.0),
                    (y - lo[b, 1], 0.0, -1.0, 0.0),
                    (hi[b, 1] - y, 0.0, 1.0, 0.0),
                    (z - lo[b, 2], 0.0, 0.0, -1.0),
                    (hi[b, 2] - z, 0.0, 0.0, 1.0),
                ):
                    if d < depth:
                        depth, nx, ny, nz = d, ex, ey, ez
                phi += depth * depth
                vx, vy, vz = depth * nx, depth * ny, depth * nz
                for i in range(iend + 1):
                    if i <= skel[k]:
                        rx, ry, rz, w = x - ow[i, 0], y - ow[i, 1], z - ow[i, 2], 1.0
                    else:
                        rx, ry, rz, w = bx - ow[i, 0], by - ow[i, 1], bz - ow[i, 2], t
                    if geom[i, 0] == 0.0:  # a . (r x v)
                        cx, cy, cz = ry * vz - rz * vy, rz * vx - rx * vz, rx * vy - ry * vx
                        grad[int(geom[i, 1])] += w * (aw[i, 0] * cx + aw[i, 1] * cy + aw[i, 2] * cz)
                    else:
                        grad[int(geom[i, 1])] += w * (aw[i, 0] * vx + aw[i, 1] * vy + aw[i, 2] * vz)
    return phi, count


def null_project(geom, C, aw, ow, dq, lam_rel):
    """``dq`` less its part that moves the tool point: dq - J_E^T (J_E J_E^T + lam I)^-1 J_E dq, in place.

    ``lam`` is ``lam_rel`` times the mean diagonal of J_E J_E^T (a damping relative to the arm's size).
    """
    S = C.shape[0] - 1
    ex, ey, ez = C[S, 0], C[S, 1], C[S, 2]
    m = aw.shape[0]
    a00 = a01 = a02 = a11 = a12 = a22 = 0.0
    y0 = y1 = y2 = 0.0
    for i in range(m):
        if geom[i, 0] == 0.0:
            rx, ry, rz = ex - ow[i, 0], ey - ow[i, 1], ez - ow[i, 2]
            jx = aw[i, 1] * rz - aw[i, 2] * ry
            jy = aw[i, 2] * rx - aw[i, 0] * rz
            jz = aw[i, 0] * ry - aw[i, 1] * rx
        else:
            jx, jy, jz = aw[i, 0], aw[i, 1], aw[i, 2]
        v = dq[int(geom[i, 1])]
        y0 += jx * v
        y1 += jy * v
        y2 += jz * v
        a00 += jx * jx
        a01 += jx * jy
        a02 += jx * jz
        a11 += jy * jy
        a12 += jy * jz
        a22 += jz * jz
    lam = lam_rel * (a00 + a11 + a22) / 3.0 + 1e-300
    a00 += lam
    a11 += lam
    a22 += lam
    c00, c01, c02 = a11 * a22 - a12 * a12, a02 * a12 - a01 * a22, a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    if det == 0.0:
        return
    c11, c12, c22 = a00 * a22 - a02 * a02, a01 * a02 - a00 * a12, a00 * a11 - a01 * a01
    z0 = (c00 * y0 + c01 * y1 + c02 * y2) / det
    z1 = (c01 * y0 + c11 * y1 + c12 * y2) / det
    z2 = (c02 * y0 + c12 * y1 + c22 * y2) / det
    for i in range(m):
        if geom[i, 0] == 0.0:
            rx, ry, rz = ex - ow[i, 0], ey - ow[i, 1], ez - ow[i, 2]
            jx = aw[i, 1] * rz - aw[i, 2] * ry
            jy = aw[i, 2] * rx - aw[i, 0] * rz
            jz = aw[i, 0] * ry - aw[i, 1] * rx
        else:
            jx, jy, jz = aw[i, 0], aw[i, 1], aw[i, 2]
        dq[int(geom[i, 1])] -= jx * z0 + jy * z1 + jz * z2


def push_clear(
    geom,
    limits,
    target,
    q,
    work,
    lam2,
    lam2_min,
    lam2_max,
    sgeom,
    skel,
    C,
    aw,
    ow,
    wts,
    wstart,
    gfirst,
    glo,
    ghi,
    grad,
    qn,
    tol2,
    max_steps,
):
    """Push chain positions ``q`` (in place, on the target) out of the grown boxes; the count g left.

    ``q`` changes only by kept steps, each ending on the target (|e_p|^2 <= ``tol2``).
    """
    lo, hi = limits[0], limits[1]
    n = q.shape[0]
    _walk(sgeom, skel, q, C, aw, ow)
    phi, count = penetration(sgeom, skel, C, aw, ow, wts, wstart, gfirst, glo, ghi, grad)
    step = 0.1
    for _ in range(max_steps):
        if count == 0 or step < MIN_STEP_RAD:
            break
        null_project(sgeom, C, aw, ow, grad, 1e-6)
        big = 0.0
        for c in range(n):
            big = max(big, abs(grad[c]))
        if big == 0.0:
            break
        for c in range(n):
            v = q[c] + grad[c] * (step / big)
            qn[c] = min(max(v, lo[c]), hi[c])
        ep2, er2, it = _lm_solve(geom, limits, 3, target, 0.0, qn, work, 20, 1e-26, 0.0, lam2, lam2_min, lam2_max)
        _walk(sgeom, skel, qn, C, aw, ow)
        phi_n, count_n = penetration(sgeom, skel, C, aw, ow, wts, wstart, gfirst, glo, ghi, grad)
        if ep2 <= tol2 and (count_n == 0 or phi_n < phi):
            for c in range(n):
                q[c] = qn[c]
            phi, count = phi_n, count_n
            step = min(step * 1.5, 0.5)
        else:
            step *= 0.5
            _walk(sgeom, skel, q, C, aw, ow)
            phi, count = penetration(sgeom, skel, C, aw, ow, wts, wstart, gfirst, glo, ghi, grad)
    return count


if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA") and chain_kernel.BACKEND == "numba":
    import numba

    _jit = numba.njit(cache=True, nogil=True)
    penetration = _jit(penetration)
    null_project = _jit(null_project)
    push_clear = _jit(push_clear)


def push_buffers(n: int) -> tuple[np.ndarray, np.ndarray]:
    """The push's scratch: the gradient and the trial positions (n,)."""
    return np.zeros(n), np.zeros(n)
