"""The batch's order: a space-filling order of its targets, and the way back to target order.

* :func:`space_filling_order` -- a deterministic Morton (Z-order) order of the
  targets, so that neighbours in the order are near in space (the batch's warm
  starts chain along it).
* :func:`in_target_order` -- a batch solved in that order put back in target
  order with each answer's success (error and joint limits), in one compiled pass.

Compiled by numba when the chain kernel is (plain Python otherwise, as ``ik._fast``).
"""

from __future__ import annotations

import math

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel


def _morton_codes(P, bits, out):
    """Fill ``out`` (N,) with each point's Morton code on a 2^bits grid over the bounding box of ``P`` (N, 3)."""
    top = (1 << bits) - 1
    lo = np.empty(3)
    scale = np.empty(3)
    for a in range(3):
        a_min = a_max = P[0, a]
        for i in range(P.shape[0]):
            a_min = min(a_min, P[i, a])
            a_max = max(a_max, P[i, a])
        lo[a] = a_min
        scale[a] = top / (a_max - a_min) if a_max > a_min else 0.0
    for i in range(P.shape[0]):
        code = 0
        for a in range(3):
            v = (P[i, a] - lo[a]) * scale[a]
            cell = 0 if not v > 0.0 else (top if v >= top else int(v))
            if bits <= 10:  # bit b to bit 3 b by masks (the loop's bits, in 4 steps)
                cell = (cell | (cell << 16)) & 0x030000FF
                cell = (cell | (cell << 8)) & 0x0300F00F
                cell = (cell | (cell << 4)) & 0x030C30C3
                cell = (cell | (cell << 2)) & 0x09249249
                code |= cell << a
            else:
                for b in range(bits):
                    code |= ((cell >> b) & 1) << (3 * b + a)
        out[i] = code


def space_filling_order(P: np.ndarray, bits: int = 10) -> np.ndarray:
    """A deterministic order of the points ``P`` (N, 3) in which neighbours in the order are near in space.

    The Morton (Z-order) code of each point on a 2^bits grid over the points'
    bounding box, sorted stably; ties keep index order.
    """
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    if not len(P):
        return np.zeros(0, dtype=np.int64)
    n = len(P)
    key = np.empty(n, dtype=np.int64)
    _morton_codes(P, bits, key)
    if 3 * bits + n.bit_length() > 62:
        return np.argsort(key, kind="stable")
    # code * n + index: distinct keys in the stable order, and sorting plain integers is faster than argsort.
    key *= n
    key += np.arange(n)
    key.sort()
    return key % n


def in_target_order(order, Q, eeT, P, kernel, lo, hi, slack: float, tolerance: float):
    """A batch solved in ``order`` (row ``k`` is target ``order[k]``) put back in target order, in one compiled pass.

    ``Q`` (N, nq) joints, ``eeT`` (3, N) tool points by Drake FK, ``P`` (N, 3)
    targets, ``kernel`` (N, 4) the kernel's rows (|e_p|^2, |e_R|^2, steps,
    starts), all in solving order.  Returns ``(q, tip (N, 3), err, raw, steps,
    starts, success)`` in target order, each a new array: ``err`` = |tip - P|
    (as ``np.sqrt(np.sum((eeT.T - P) ** 2, axis=1))``), ``raw`` the kernel's
    own error, ``steps``/``starts`` int64; ``success``: ``err <= tolerance``
    and ``max(lo - q, q - hi) <= slack`` over the joints (NaN fails).
    """
    N, nq = Q.shape
    f, i = np.empty, np.int64
    out = (f((N, nq)), f((N, 3)), f(N), f(N), f(N, dtype=i), f(N, dtype=i), f(N, dtype=np.bool_))
    _put_back(np.asarray(order, dtype=np.int64), Q, eeT, P, kernel, lo, hi, float(slack), float(tolerance), out)
    return out


def _put_back(order, Q, eeT, P, kernel, lo, hi, slack, tolerance, out):
    """Rows ``k`` of a batch in solving order to rows ``order[k]`` of ``out`` in target order, with each success.

    ``out``: (q, tool point, err, raw, steps, starts, success), as ``in_target_order``.
    """
    q2, ee2, err2, raw2, steps2, starts2, success = out
    for k in range(order.shape[0]):
        i = order[k]
        within = True
        for j in range(Q.shape[1]):
            v = Q[k, j]
            q2[i, j] = v
            if not (lo[j] - v <= slack and v - hi[j] <= slack):
                within = False
        x, y, z = eeT[0, k], eeT[1, k], eeT[2, k]
        ee2[i, 0], ee2[i, 1], ee2[i, 2] = x, y, z
        dx, dy, dz = x - P[k, 0], y - P[k, 1], z - P[k, 2]
        e = math.sqrt((dx * dx + dy * dy) + dz * dz)
        err2[i], raw2[i] = e, math.sqrt(kernel[k, 0])
        steps2[i], starts2[i] = int(kernel[k, 2]), int(kernel[k, 3])
        success[i] = within and e <= tolerance


if chain_kernel.BACKEND == "numba":
    import numba

    _morton_codes = numba.njit(cache=True, nogil=True)(_morton_codes)
    _put_back = numba.njit(cache=True, nogil=True)(_put_back)
