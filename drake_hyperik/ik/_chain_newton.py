"""Compiled Newton pieces of the path programs over any serial chain (Eqs. 7-8, the whole path).

Built on ``ik._chain_kernel.fk_jacobian`` (the chain packed by ``ik._fast.pack_chain``):

* ``kkt_newton_path``: Eqs. (7)-(8) waypoint after waypoint in one call.  At
  waypoint k, from q = q_prev (the row before, or the start), each step solves
  the problem linearised at q (``paths._waypoint_newton`` derives it): with
  r = q - q_prev, c = E(q) - P_k and J = dE/dq,

      dq = -r + J^T (J J^T)^-1 (J r - c),

  until the step and c are below their tolerances; the answer is the next
  waypoint's q_prev.  It stops at the first waypoint that does not converge,
  leaves the joint limits or meets a singular J J^T.
* ``positions_jacobians``: E(q_k) and J_k for a batch of configurations.
* ``position_hessians``: the exact sum_i lambda_i d^2 E_i / dq^2 per
  configuration, from the axes and the Jacobian columns (no differences):
  with c_l the column of axis l (a_l x (p - o_l) revolute, a_l prismatic),
  d c_l / dq_j = a_j x c_l for a revolute axis j at or before l, and 0 when
  axis j is prismatic, so entry (j, l), j <= l, is lambda . (a_j x c_l).

Nothing here decides success: every answer is verified by its caller (Drake
FK, limits, clearance).  Compiled by numba with the chain kernel, else plain
Python (``DRAKE_HYPERIK_NO_NUMBA=1``).
"""

from __future__ import annotations

from math import sqrt

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.ik._packed_chain import pack_chain


def packed_chain(arm_or_model) -> tuple[np.ndarray, np.ndarray]:
    """``(geom, cols)``: an arm's chain in the kernel's layout and the arm position of each column.

    A model's (``ArmModel``) is the one ``ik._fast.fast_solver`` keeps for it, packed once.
    """
    if hasattr(arm_or_model, "plant"):
        solver = fast_solver(arm_or_model)
        return solver.geom, solver.columns
    arm = as_arm(arm_or_model)
    cols = np.array(arm.chain.position_indices, dtype=np.int64)
    return pack_chain(arm.chain, arm.q_lower[cols], arm.q_upper[cols])[0], cols


def _gather(q, cols, qc):
    for c in range(cols.shape[0]):
        qc[c] = q[cols[c]]


def _full_jacobian(Jc, cols, J):
    """J (3, n) of the arm's positions from the chain's columns ``Jc`` (6, m)."""
    for i in range(3):
        for c in range(J.shape[1]):
            J[i, c] = 0.0
        for c in range(cols.shape[0]):
            J[i, cols[c]] += Jc[i, c]


def kkt_newton_path(geom, cols, lo, hi, P, q_start, Q, steps, max_iterations, step_tol, err_tol):
    """Eqs. (7)-(8) at every row of ``P`` (N, 3), each from the answer before (``q_start`` first).

    Args:
        geom: The packed chain.
        cols: The arm position of each chain column (int64).
        lo, hi: Joint limits of the arm's positions (n,).
        P: Waypoints (N, 3), m.
        q_start: q_prev of the first waypoint (n,).
        Q: (N, n), filled with the answers of the rows solved.
        steps: (N,) int64, filled with the steps of each row tried.
        max_iterations: Steps per waypoint before giving up.
        step_tol: Converged when the next step's largest move is below this (rad) ...
        err_tol: ... and |c| is below this (m).

    Returns:
        The number of leading rows solved (N when every waypoint converged).
    """
    n = q_start.shape[0]
    m = cols.shape[0]
    naxes = geom.shape[0] - 1
    Jc = np.zeros((6, m))
    aw = np.zeros((3, naxes))
    ow = np.zeros((3, naxes))
    pose = np.zeros(12)
    J = np.zeros((3, n))
    qc = np.zeros(m)
    q = np.zeros(n)
    qp = np.zeros(n)
    r = np.zeros(n)
    for i in range(n):
        qp[i] = q_start[i]
    for k in range(P.shape[0]):
        for i in range(n):
            q[i] = qp[i]
        ok = False
        it = 0
        while it < max_iterations:
            it += 1
            _gather(q, cols, qc)
            chain_kernel.fk_jacobian(geom, qc, 3, 1.0, Jc, aw, ow, pose)
            _full_jacobian(Jc, cols, J)
            c0, c1, c2 = pose[0] - P[k, 0], pose[1] - P[k, 1], pose[2] - P[k, 2]
            m00 = m01 = m02 = m11 = m12 = m22 = 0.0
            b0, b1, b2 = -c0, -c1, -c2
            for i in range(n):
                r[i] = q[i] - qp[i]
                j0, j1, j2 = J[0, i], J[1, i], J[2, i]
                m00 += j0 * j0
                m01 += j0 * j1
                m02 += j0 * j2
                m11 += j1 * j1
                m12 += j1 * j2
                m22 += j2 * j2
                b0 += j0 * r[i]
                b1 += j1 * r[i]
                b2 += j2 * r[i]
            d00 = m11 * m22 - m12 * m12
            d01 = m02 * m12 - m01 * m22
            d02 = m01 * m12 - m02 * m11
            d11 = m00 * m22 - m02 * m02
            d12 = m01 * m02 - m00 * m12
            d22 = m00 * m11 - m01 * m01
            det = m00 * d00 + m01 * d01 + m02 * d02
            if not det > 0.0:
                break  # J J^T singular
            w0 = (d00 * b0 + d01 * b1 + d02 * b2) / det
            w1 = (d01 * b0 + d11 * b1 + d12 * b2) / det
            w2 = (d02 * b0 + d12 * b1 + d22 * b2) / det
            big = 0.0
            for i in range(n):
                dq = J[0, i] * w0 + J[1, i] * w1 + J[2, i] * w2 - r[i]
                r[i] = dq
                if abs(dq) > big:
                    big = abs(dq)
            if big <= step_tol and sqrt(c0 * c0 + c1 * c1 + c2 * c2) <= err_tol:
                ok = True  # the KKT conditions hold at q to the tolerances
                break
            inside = True
            for i in range(n):
                v = q[i] + r[i]
                q[i] = v
                if not (v >= lo[i] and v <= hi[i]):  # also catches NaN
                    inside = False
            if not inside:
                break
        steps[k] = it
        if not ok:
            return k
        for i in range(n):
            Q[k, i] = q[i]
            qp[i] = q[i]
    return P.shape[0]


def positions_jacobians(geom, cols, Q, p, J):
    """E(q_k) into ``p`` (N, 3) and dE/dq into ``J`` (N, 3, n) for every row of ``Q`` (N, n)."""
    m = cols.shape[0]
    naxes = geom.shape[0] - 1
    Jc = np.zeros((6, m))
    aw = np.zeros((3, naxes))
    ow = np.zeros((3, naxes))
    pose = np.zeros(12)
    qc = np.zeros(m)
    for k in range(Q.shape[0]):
        _gather(Q[k], cols, qc)
        chain_kernel.fk_jacobian(geom, qc, 3, 1.0, Jc, aw, ow, pose)
        p[k, 0], p[k, 1], p[k, 2] = pose[0], pose[1], pose[2]
        _full_jacobian(Jc, cols, J[k])


def position_hessians(geom, cols, Q, lam, H):
    """``H[k]`` (n, n) = sum_i lam[k, i] d^2 E_i(q_k) / dq^2 for every row of ``Q`` (exact; module docstring)."""
    m = cols.shape[0]
    naxes = geom.shape[0] - 1
    n = Q.shape[1]
    Jc = np.zeros((6, m))
    aw = np.zeros((3, naxes))
    ow = np.zeros((3, naxes))
    pose = np.zeros(12)
    qc = np.zeros(m)
    for k in range(Q.shape[0]):
        _gather(Q[k], cols, qc)
        chain_kernel.fk_jacobian(geom, qc, 3, 1.0, Jc, aw, ow, pose)
        for a in range(n):
            for b in range(n):
                H[k, a, b] = 0.0
        l0, l1, l2 = lam[k, 0], lam[k, 1], lam[k, 2]
        for j in range(naxes):
            if geom[j, 0] != 0.0:
                continue  # a prismatic axis turns no later column
            a0, a1, a2 = aw[0, j], aw[1, j], aw[2, j]
            cj = int(geom[j, 1])
            # lambda . (a_j x c_l) = c_l . (lambda x a_j)
            x0, x1, x2 = l1 * a2 - l2 * a1, l2 * a0 - l0 * a2, l0 * a1 - l1 * a0
            for ax in range(j, naxes):
                cl = int(geom[ax, 1])
                v = x0 * Jc[0, cl] + x1 * Jc[1, cl] + x2 * Jc[2, cl]
                ga, gb = cols[cj], cols[cl]
                H[k, ga, gb] += v
                if ax != j:
                    H[k, gb, ga] += v


BACKEND = chain_kernel.BACKEND
"""``numba`` when these functions are compiled (with the chain kernel), else ``python``."""

if BACKEND == "numba":
    import numba

    _jit = numba.njit(cache=True, nogil=True)
    _gather = _jit(_gather)
    _full_jacobian = _jit(_full_jacobian)
    kkt_newton_path = _jit(kkt_newton_path)
    positions_jacobians = _jit(positions_jacobians)
    position_hessians = _jit(position_hessians)
