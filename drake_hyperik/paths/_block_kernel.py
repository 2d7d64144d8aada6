"""Compiled block Cholesky of the whole-path program's reduced system (block tridiagonal, O(N)).

    [D_0 + s I   B_0                    ] [y_0]   [r_0]
    [B_0^T       D_1 + s I   B_1        ] [y_1] = [r_1]
    [            ...         ...    ... ] [...]   [...]

Block k has ``sizes[k]`` unknowns (the leading part of its padded square
arrays is used), and ``s`` is a Levenberg shift added to every diagonal block.
Factor: X_k = L_{k-1}^{-1} B_{k-1}, L_k L_k^T = D_k + s I - X_k^T X_k; then
forward z_k = L_k^{-1} (r_k - X_k^T z_{k-1}) and back
y_k = L_k^{-T} (z_k - X_{k+1} y_{k+1}).  Compiled by numba with the chain
kernel, else plain Python.
"""

from __future__ import annotations

from math import sqrt

import numpy as np

from drake_hyperik.ik import chain_kernel

__all__ = ["block_cholesky_solve"]


def block_cholesky_solve(D, B, r, sizes, shift, y):
    """Solve the shifted system into ``y`` (N, s); False when a pivot block is not positive definite.

    Args:
        D: Diagonal blocks (N, s, s).
        B: Super-diagonal blocks (N - 1, s, s) (block k couples k and k + 1).
        r: Right-hand side (N, s).
        sizes: Unknowns of each block (N,) int64, each <= s.
        shift: Added to every diagonal entry.
        y: (N, s), filled with the solution (zero past each block's size).
    """
    N, s = D.shape[0], D.shape[1]
    L = np.zeros((N, s, s))
    X = np.zeros((N, s, s))  # X[k] = L_{k-1}^{-1} B_{k-1} (X[0] unused)
    z = np.zeros((N, s))
    M = np.zeros((s, s))
    for k in range(N):
        sk = sizes[k]
        sp = sizes[k - 1] if k else 0
        for i in range(sk):
            for j in range(i + 1):
                v = D[k, i, j]
                for t in range(sp):
                    v -= X[k, t, i] * X[k, t, j]
                M[i, j] = v
            M[i, i] += shift
        for j in range(sk):  # Cholesky, lower, into L[k]
            v = M[j, j]
            for t in range(j):
                v -= L[k, j, t] * L[k, j, t]
            if not v > 0.0:
                return False
            d = sqrt(v)
            L[k, j, j] = d
            for i in range(j + 1, sk):
                w = M[i, j]
                for t in range(j):
                    w -= L[k, i, t] * L[k, j, t]
                L[k, i, j] = w / d
        for i in range(sk):  # z_k = L_k^{-1} (r_k - X_k^T z_{k-1})
            v = r[k, i]
            for t in range(sp):
                v -= X[k, t, i] * z[k - 1, t]
            for t in range(i):
                v -= L[k, i, t] * z[k, t]
            z[k, i] = v / L[k, i, i]
        if k + 1 < N:  # X_{k+1} = L_k^{-1} B_k, column by column
            sn = sizes[k + 1]
            for c in range(sn):
                for i in range(sk):
                    v = B[k, i, c]
                    for t in range(i):
                        v -= L[k, i, t] * X[k + 1, t, c]
                    X[k + 1, i, c] = v / L[k, i, i]
    for k in range(N - 1, -1, -1):
        sk = sizes[k]
        for i in range(s):
            y[k, i] = 0.0
        for i in range(sk - 1, -1, -1):
            v = z[k, i]
            if k + 1 < N:
                for c in range(sizes[k + 1]):
                    v -= X[k + 1, i, c] * y[k + 1, c]
            for t in range(i + 1, sk):
                v -= L[k, t, i] * y[k, t]
            y[k, i] = v / L[k, i, i]
    return True


if chain_kernel.BACKEND == "numba":
    import numba

    block_cholesky_solve = numba.njit(cache=True, nogil=True)(block_cholesky_solve)
