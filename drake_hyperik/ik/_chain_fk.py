"""Forward kinematics, Jacobian and residual of a packed serial chain (the chain kernel's model).

The chain is packed by ``ik._packed_chain.pack_chain``; one pass base -> tip
accumulates the world rotation R and position p,

    p <- p + R p_before,  R <- R R_before,  a_k = R axis_k,  o_k = p,
    revolute: R <- R Rot(axis_k, q_k) (Rodrigues);  prismatic: p <- p + a_k q_k,

and the geometric Jacobian of the tool point is column k = a_k x (p_E - o_k)
(revolute) or a_k (prismatic) in the translational rows, a_k or 0 in the
rotational rows.  ``residual`` is P - p_E and, for poses, the orientation error
w log(R_WT R_WE^T).  Compiled by numba as ``ik._chain_kernel`` is (the same
switch, ``DRAKE_HYPERIK_NO_NUMBA=1``).
"""

from __future__ import annotations

import os
from math import atan2, cos, sin, sqrt
from typing import Any


def fk_jacobian(geom, q, mode, w, J, aw, ow, pose):
    """Tool pose and Jacobian of the packed chain at ``q``.

    Args:
        geom: The packed chain (``ik._packed_chain.pack_chain``).
        q: Chain positions (n,).
        mode: 3 (position rows only) or 6 (also the rotational rows, times ``w``).
        w: Orientation weight (m/rad) of the rotational rows.
        J: (6, n), filled (rows 0-2 translational; 3-5 rotational times ``w`` if mode 6).
        aw, ow: (3, m) scratch: each axis' world direction and origin.
        pose: (12,), filled with p_E (3) and R_WE (9, row-major).

    Long on purpose: one compiled pass on scalars (the rotation and position
    accumulated in 12 locals), which helpers would pass back and forth per axis.
    ``geom`` is read by two indices, never by row: a row view costs numba two
    atomic reference counts, more than the arithmetic of an axis.
    """
    m = geom.shape[0] - 1
    # Every axis' cosine and sine first, parked in aw[0] and ow[0] (read back below before the slot is
    # overwritten): independent of the rotation's chain of products, so they overlap instead of waiting.
    for k in range(m):
        t = q[int(geom[k, 1])]
        aw[0, k] = cos(t)
        ow[0, k] = sin(t)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    p0 = p1 = p2 = 0.0
    c = s = 0.0
    for k in range(m + 1):
        if k < m:
            c = aw[0, k]
            s = ow[0, k]
        b0, b1, b2 = geom[k, 14], geom[k, 15], geom[k, 16]
        p0 += r00 * b0 + r01 * b1 + r02 * b2
        p1 += r10 * b0 + r11 * b1 + r12 * b2
        p2 += r20 * b0 + r21 * b1 + r22 * b2
        if geom[k, 17] == 0.0:  # R <- R R_before
            s00, s01, s02, s10, s11, s12, s20, s21, s22 = (
                geom[k, 5],
                geom[k, 6],
                geom[k, 7],
                geom[k, 8],
                geom[k, 9],
                geom[k, 10],
                geom[k, 11],
                geom[k, 12],
                geom[k, 13],
            )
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
        a0, a1, a2 = geom[k, 2], geom[k, 3], geom[k, 4]
        w0 = r00 * a0 + r01 * a1 + r02 * a2
        w1 = r10 * a0 + r11 * a1 + r12 * a2
        w2 = r20 * a0 + r21 * a1 + r22 * a2
        aw[0, k], aw[1, k], aw[2, k] = w0, w1, w2
        ow[0, k], ow[1, k], ow[2, k] = p0, p1, p2
        t = q[int(geom[k, 1])]
        code = geom[k, 18]
        if geom[k, 0] == 0.0 and code != 0.0:
            # About a unit axis of the frame: two columns of R turn.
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
        elif geom[k, 0] == 0.0:
            # Row i of R Rot(a, t) = c r_i + s (r_i x a) + (1 - c) (r_i . a) a.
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


NO_REFCOUNTS: dict[str, Any] = {"cache": True, "nogil": True, "_nrt": False}
"""``numba.njit`` options of the chain kernel's functions: compiled without reference counting.

Safe for a function that allocates nothing and returns no array (these return
scalars): every array it sees is its caller's, alive for the call.  A compiled
call with reference counting increfs each array argument on entry and decrefs
it on exit, each an atomic ``NRT_incref``/``NRT_decref`` (~10 ns; ``box_step``'s
11 array arguments cost more than a position step's arithmetic).
"""

if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA"):
    try:
        import numba
    except ImportError:  # the plain-Python fallback stays in place
        numba = None  # type: ignore[assignment]  # the optional module's absence
    if numba is not None:
        _jit = numba.njit(**NO_REFCOUNTS)
        fk_jacobian = _jit(fk_jacobian)
        rotation_log = _jit(rotation_log)
        residual = _jit(residual)
