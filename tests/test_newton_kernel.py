"""The compiled linear algebra of the whole-path Newton steps (paths._newton_kernel) against numpy's dense answers."""

import numpy as np

from drake_hyperik.paths._newton_kernel import block_cholesky_solve, null_space_qr, qr_multipliers


def _block_system(rng, sizes, s):
    """A random SPD block-tridiagonal system in padded blocks, and its dense matrix."""
    at = np.concatenate([[0], np.cumsum(sizes)])
    G = rng.normal(size=(at[-1], at[-1]))
    S = G @ G.T
    M = np.zeros_like(S)
    for k in range(len(sizes)):
        for j in (k - 1, k, k + 1):
            if 0 <= j < len(sizes):
                M[at[k] : at[k + 1], at[j] : at[j + 1]] = S[at[k] : at[k + 1], at[j] : at[j + 1]]
    M += np.eye(len(M)) * 10 * np.abs(M).sum(axis=1).max()
    N = len(sizes)
    D, B = np.zeros((N, s, s)), np.zeros((N - 1, s, s))
    for k in range(N):
        D[k, : sizes[k], : sizes[k]] = M[at[k] : at[k + 1], at[k] : at[k + 1]]
        if k < N - 1:
            B[k, : sizes[k], : sizes[k + 1]] = M[at[k] : at[k + 1], at[k + 1] : at[k + 2]]
    return D, B, M, at


def test_block_cholesky_with_mixed_sizes_and_a_shift_equals_the_dense_solve():
    """Blocks of 6 and 5 unknowns in padded arrays, shifted by s: the solution is numpy's of (M + s I), zero in the padding."""
    rng = np.random.default_rng(3)
    sizes = np.array([6, 5, 6, 6, 5, 6], dtype=np.int64)
    D, B, M, at = _block_system(rng, sizes, 6)
    r = rng.normal(size=(len(sizes), 6))
    r[sizes == 5, 5] = 0.0
    y = np.zeros_like(r)
    assert block_cholesky_solve(D, B, r, sizes, 0.25, y)
    dense = np.linalg.solve(M + 0.25 * np.eye(len(M)), np.concatenate([r[k, : sizes[k]] for k in range(len(sizes))]))
    assert np.allclose(np.concatenate([y[k, : sizes[k]] for k in range(len(sizes))]), dense, atol=1e-12)
    assert np.all(y[sizes == 5, 5] == 0.0)


def test_block_cholesky_refuses_an_indefinite_system():
    """A diagonal block with a negative eigenvalue is reported (False) instead of solved."""
    D = np.array([np.eye(3), -np.eye(3)])
    B = np.zeros((1, 3, 3))
    assert not block_cholesky_solve(D, B, np.ones((2, 3)), np.array([3, 3], dtype=np.int64), 0.0, np.zeros((2, 3)))


def test_null_space_qr_splits_each_waypoint_into_a_minimum_norm_step_and_its_null_space():
    """For 3- and 4-row A_k: A_k Z_k = 0 with Z_k orthonormal, A_k dq_p = -c_k, and dq_p is numpy's minimum-norm solution."""
    rng = np.random.default_rng(4)
    N, n = 7, 9
    rows = np.array([3, 4, 3, 3, 4, 3, 3], dtype=np.int64)
    A, c = rng.normal(size=(N, 4, n)), rng.normal(size=(N, 4))
    Q, R, Z, dqp = np.zeros((N, n, n)), np.zeros((N, 4, 4)), np.zeros((N, n, n - 3)), np.zeros((N, n))
    assert null_space_qr(A, rows, c, Q, R, Z, dqp)
    for k in range(N):
        r = rows[k]
        Zk = Z[k, :, : n - r]
        assert np.abs(A[k, :r] @ Zk).max() <= 1e-12
        assert np.allclose(Zk.T @ Zk, np.eye(n - r), atol=1e-12)
        assert np.all(Z[k, :, n - r :] == 0.0)
        assert np.allclose(dqp[k], -np.linalg.pinv(A[k, :r]) @ c[k, :r], atol=1e-12)


def test_null_space_qr_takes_bound_rows_beyond_the_fourth():
    """With up to 7 rows (a margin and joint-bound rows e_j), A_k Z_k = 0, Z_k orthonormal, dq_p minimum norm, and
    the multipliers are numpy's least-squares ones."""
    rng = np.random.default_rng(5)
    N, n, m = 4, 9, 7
    rows = np.array([3, 7, 5, 6], dtype=np.int64)
    A, c = rng.normal(size=(N, m, n)), rng.normal(size=(N, m))
    A[1, 4:7] = np.eye(n)[[0, 4, 8]]  # joint-bound rows
    Q, R, Z, dqp = np.zeros((N, n, n)), np.zeros((N, m, m)), np.zeros((N, n, n - 3)), np.zeros((N, n))
    assert null_space_qr(A, rows, c, Q, R, Z, dqp)
    V, lam = rng.normal(size=(N, n)), np.zeros((N, m))
    qr_multipliers(Q, R, rows, V, lam)
    for k in range(N):
        r = rows[k]
        Zk = Z[k, :, : n - r]
        assert np.abs(A[k, :r] @ Zk).max() <= 1e-12 and np.allclose(Zk.T @ Zk, np.eye(n - r), atol=1e-12)
        assert np.allclose(dqp[k], -np.linalg.pinv(A[k, :r]) @ c[k, :r], atol=1e-12)
        assert np.allclose(lam[k, :r], -np.linalg.lstsq(A[k, :r].T, V[k], rcond=None)[0], atol=1e-10)
        assert np.all(lam[k, r:] == 0.0)


def test_qr_multipliers_are_the_least_squares_multipliers():
    """lambda_k = -(A_k A_k^T)^-1 A_k v_k from the QR factors equals numpy's least-squares solution of A_k^T lambda = -v_k."""
    rng = np.random.default_rng(5)
    N, n = 5, 9
    rows = np.array([3, 4, 4, 3, 3], dtype=np.int64)
    A, c, V = rng.normal(size=(N, 4, n)), rng.normal(size=(N, 4)), rng.normal(size=(N, n))
    Q, R, Z, dqp = np.zeros((N, n, n)), np.zeros((N, 4, 4)), np.zeros((N, n, n - 3)), np.zeros((N, n))
    assert null_space_qr(A, rows, c, Q, R, Z, dqp)
    lam = np.zeros((N, 4))
    qr_multipliers(Q, R, rows, V, lam)
    for k in range(N):
        r = rows[k]
        assert np.allclose(lam[k, :r], np.linalg.lstsq(A[k, :r].T, -V[k], rcond=None)[0], atol=1e-12)
        assert np.all(lam[k, r:] == 0.0)


def test_null_space_qr_reports_a_rank_deficient_waypoint():
    """A waypoint whose margin row is zero (rank 3 of 4 rows) is reported (False), not divided by zero."""
    A = np.zeros((1, 4, 9))
    A[0, :3, :3] = np.eye(3)
    Q, R, Z, dqp = np.zeros((1, 9, 9)), np.zeros((1, 4, 4)), np.zeros((1, 9, 6)), np.zeros((1, 9))
    assert not null_space_qr(A, np.array([4], dtype=np.int64), np.zeros((1, 4)), Q, R, Z, dqp)


def test_min_norm_steps_equal_the_pseudo_inverse_and_flag_a_zero_row():
    """min_norm_steps gives -A_k^+ c_k (numpy's pinv) for 3 and 4 rows, and flags a waypoint with a zero row (its step zero)."""
    from drake_hyperik.paths._newton_kernel import min_norm_steps

    rng = np.random.default_rng(5)
    N, m, n = 4, 5, 9
    A, c = rng.normal(size=(N, m, n)), rng.normal(size=(N, m))
    rows = np.array([3, 4, 5, 4], dtype=np.int64)
    A[3, 3] = 0.0  # waypoint 3: its margin row is zero
    dq, ok = np.zeros((N, n)), np.zeros(N, dtype=np.bool_)
    min_norm_steps(A, rows, c, dq, ok)
    assert ok.tolist() == [True, True, True, False]
    for k in range(3):
        assert np.allclose(dq[k], -np.linalg.pinv(A[k, : rows[k]]) @ c[k, : rows[k]], atol=1e-12)
    assert not dq[3].any()
