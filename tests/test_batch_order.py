"""The batch's order (ik._batch_order): the space-filling order of the targets, and the way back to target order."""

from __future__ import annotations

import math

import numpy as np

from drake_hyperik.ik._batch_order import in_target_order, space_filling_order


def test_space_filling_order_is_a_permutation_that_keeps_neighbours_near():
    """space_filling_order returns a permutation whose consecutive points are nearer, on average, than the given order's."""
    P = np.random.default_rng(3).uniform(-1.0, 1.0, (400, 3))
    order = space_filling_order(P)
    assert sorted(order.tolist()) == list(range(400))
    step = np.linalg.norm(np.diff(P[order], axis=0), axis=1).mean()
    assert step < 0.5 * np.linalg.norm(np.diff(P, axis=0), axis=1).mean()
    assert np.array_equal(order, space_filling_order(P))  # deterministic


def _morton_reference(P, bits):
    """Each point's Morton code bit by bit (the definition), as a plain loop."""
    lo, top = P.min(axis=0), (1 << bits) - 1
    span = P.max(axis=0) - lo
    scale = np.where(span > 0, top / np.where(span > 0, span, 1.0), 0.0)
    codes = []
    for p in P:
        code = 0
        for a in range(3):
            v = (p[a] - lo[a]) * scale[a]
            cell = 0 if not v > 0.0 else (top if v >= top else int(v))
            for b in range(bits):
                code |= ((cell >> b) & 1) << (3 * b + a)
        codes.append(code)
    return np.array(codes)


def test_space_filling_order_is_the_stable_sort_of_the_morton_codes():
    """space_filling_order equals a stable argsort of bit-by-bit Morton codes, ties (repeated points) in index order."""
    rng = np.random.default_rng(21)
    coarse = np.round(rng.uniform(-1.0, 1.0, (300, 3)), 1)  # many equal codes
    for P in (rng.uniform(-1.0, 1.0, (500, 3)), coarse, np.zeros((4, 3)), rng.uniform(0.0, 1.0, (1, 3))):
        for bits in (10, 12):
            expected = np.argsort(_morton_reference(P, bits), kind="stable")
            assert np.array_equal(space_filling_order(P, bits), expected)


def test_in_target_order_puts_every_row_back_with_the_joint_limit_rule():
    """in_target_order returns rows k at order[k] with err = numpy's |tip - P| bit for bit, the kernel's rows as
    raw error, steps and starts, and success = err <= tolerance and max(lo - q, q - hi) <= slack (NaN fails)."""
    rng = np.random.default_rng(23)
    N, lo, hi = 40, np.full(3, -1.0), np.array([1.0, 1.0, np.inf])
    Q = rng.uniform(-1.2, 1.2, (N, 3))
    Q[5, 1] = math.nan
    eeT, P = rng.normal(size=(3, N)), rng.normal(size=(N, 3))
    P[::2] = eeT.T[::2] + rng.uniform(-1e-9, 1e-9, (N // 2, 3))  # half the targets within ~1e-9 of their tip
    kernel = np.column_stack([rng.uniform(size=N), rng.uniform(size=N), rng.integers(0, 30, N), rng.integers(1, 3, N)])
    order = rng.permutation(N)
    q, tip, e, r, it, st, ok = in_target_order(order, Q, eeT, P, kernel, lo, hi, 1e-6, 1e-9)
    back = np.argsort(order)
    err = np.sqrt(np.sum((eeT.T - P) ** 2, axis=1))
    raw, steps, starts = np.sqrt(kernel[:, 0]), kernel[:, 2].astype(np.int64), kernel[:, 3].astype(np.int64)
    for got, want in ((q, Q), (tip, eeT.T), (e, err), (r, raw), (it, steps), (st, starts)):
        assert np.array_equal(got, want[back], equal_nan=True)
    assert it.dtype == np.int64 and st.dtype == np.int64
    within = np.max(np.maximum(lo - Q, Q - hi), axis=1) <= 1e-6
    assert np.array_equal(ok, ((err <= 1e-9) & within)[back]) and 0 < ok.sum() < N and not ok[order[5]]
