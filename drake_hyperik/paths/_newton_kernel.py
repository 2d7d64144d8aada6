"""Compiled linear algebra of the whole-path Newton steps (``paths._whole_path_newton``).

* ``null_space_qr``: per waypoint, the constraint rows A_k (3 for the position, then
  an active margin's and the active joint bounds') factored by Householder QR, A_k^T = Q_k R_k: the last n - rows columns
  of Q_k are an orthonormal basis Z_k of the null space of A_k, and the
  minimum-norm solution of A_k dq = -c_k is dq_p = -Q_k1 R_k^{-T} c_k.
* ``min_norm_steps``: the minimum-norm steps -A_k^+ c_k alone (the correction's), by Cholesky
  of the 3x3 or 4x4 Gram matrices A_k A_k^T.
* ``qr_multipliers``: the least-squares multipliers lambda_k = -(A_k A_k^T)^-1 A_k v_k
  = -R_k^{-1} Q_k1^T v_k from the same factors.
* ``block_cholesky_solve``: the reduced system, block tridiagonal, in O(N):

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

import drake_hyperik.ik._chain_kernel as chain_kernel


def null_space_qr(A, rows, c, Q, R, Z, dqp):
    """Householder QR of every A_k^T; fills ``Q`` (N, n, n), ``R`` (N, m, m), ``Z`` (N, n, n - 3) and ``dqp`` (N, n).

    Args:
        A: Constraint rows (N, m, n); the first ``rows[k]`` (3 <= rows[k] <= min(m, n)) of waypoint k count.
        rows: Rows per waypoint (N,) int64.
        c: Constraint values (N, m), the first ``rows[k]`` counting.
        Q, R, Z, dqp: Outputs; ``Z[k]`` is zero past its n - rows[k] columns.

    Returns:
        False when some A_k is rank deficient (a zero pivot), else True.
    """
    N, m, n = A.shape[0], A.shape[1], A.shape[2]
    M = np.zeros((n, m))
    v = np.zeros(n)
    for k in range(N):
        r = rows[k]
        for i in range(n):
            for j in range(r):
                M[i, j] = A[k, j, i]
            for j in range(n):
                Q[k, i, j] = 1.0 if i == j else 0.0
        for j in range(r):
            norm = 0.0
            for i in range(j, n):
                norm += M[i, j] * M[i, j]
            norm = sqrt(norm)
            if not norm > 0.0:
                return False
            alpha = -norm if M[j, j] >= 0.0 else norm
            vn = 0.0
            for i in range(j, n):
                v[i] = M[i, j]
            v[j] -= alpha
            for i in range(j, n):
                vn += v[i] * v[i]
            if vn > 0.0:
                vn = sqrt(vn)
                for i in range(j, n):
                    v[i] /= vn
                for col in range(j, r):  # M <- (I - 2 v v^T) M
                    d = 0.0
                    for i in range(j, n):
                        d += v[i] * M[i, col]
                    for i in range(j, n):
                        M[i, col] -= 2.0 * d * v[i]
                for i in range(n):  # Q <- Q (I - 2 v v^T)
                    d = 0.0
                    for t in range(j, n):
                        d += Q[k, i, t] * v[t]
                    for t in range(j, n):
                        Q[k, i, t] -= 2.0 * d * v[t]
        for i in range(m):
            for j in range(m):
                R[k, i, j] = M[i, j] if (i < r and j < r and i <= j) else 0.0
        y = np.zeros(m)  # R^T y = -c (forward), dq_p = Q_1 y
        for i in range(r):
            s = -c[k, i]
            for t in range(i):
                s -= R[k, t, i] * y[t]
            y[i] = s / R[k, i, i]
        for i in range(n):
            s = 0.0
            for t in range(r):
                s += Q[k, i, t] * y[t]
            dqp[k, i] = s
            for t in range(n - 3):
                Z[k, i, t] = Q[k, i, r + t] if r + t < n else 0.0
    return True


def min_norm_steps(A, rows, c, dq, ok):
    """``dq[k]`` = -A_k^+ c_k = -A_k^T (A_k A_k^T)^-1 c_k for every waypoint (Cholesky of the Gram matrix).

    The correction's Gauss-Newton steps (``_whole_path_problem.Problem.corrected``): no null space is
    needed there, so no Householder vectors are accumulated.  ``ok[k]`` is False (and ``dq[k]`` zero)
    where a pivot of A_k A_k^T falls below 1e-13 of its diagonal's largest (a row zero or in the
    others' span): the caller takes the pseudo-inverse there.
    """
    N, m, n = A.shape[0], A.shape[1], A.shape[2]
    G = np.zeros((m, m))
    L = np.zeros((m, m))
    w = np.zeros(m)
    for k in range(N):
        r = rows[k]
        top = 0.0
        for i in range(r):
            for j in range(i + 1):
                s = 0.0
                for t in range(n):
                    s += A[k, i, t] * A[k, j, t]
                G[i, j] = s
            top = max(top, G[i, i])
        ok[k] = True
        for j in range(r):  # G = L L^T
            v = G[j, j]
            for t in range(j):
                v -= L[j, t] * L[j, t]
            if not v > 1e-13 * top:
                ok[k] = False
                break
            d = sqrt(v)
            L[j, j] = d
            for i in range(j + 1, r):
                u = G[i, j]
                for t in range(j):
                    u -= L[i, t] * L[j, t]
                L[i, j] = u / d
        for t in range(n):
            dq[k, t] = 0.0
        if not ok[k]:
            continue
        for i in range(r):  # L z = c
            v = c[k, i]
            for t in range(i):
                v -= L[i, t] * w[t]
            w[i] = v / L[i, i]
        for i in range(r - 1, -1, -1):  # L^T w = z
            v = w[i]
            for t in range(i + 1, r):
                v -= L[t, i] * w[t]
            w[i] = v / L[i, i]
        for i in range(r):
            for t in range(n):
                dq[k, t] -= A[k, i, t] * w[i]


def qr_multipliers(Q, R, rows, V, lam):
    """``lam[k]`` (m,) = -R_k^{-1} Q_k1^T v_k (zero past ``rows[k]``) from ``null_space_qr``'s factors."""
    N, n, m = Q.shape[0], Q.shape[1], R.shape[1]
    for k in range(N):
        r = rows[k]
        for i in range(m):
            lam[k, i] = 0.0
        for i in range(r - 1, -1, -1):
            s = 0.0
            for t in range(n):
                s -= Q[k, t, i] * V[k, t]
            for t in range(i + 1, r):
                s -= R[k, i, t] * lam[k, t]
            lam[k, i] = s / R[k, i, i]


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

    _jit = numba.njit(cache=True, nogil=True)
    block_cholesky_solve = _jit(block_cholesky_solve)
    null_space_qr = _jit(null_space_qr)
    qr_multipliers = _jit(qr_multipliers)
    min_norm_steps = _jit(min_norm_steps)
