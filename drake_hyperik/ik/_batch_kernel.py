"""The batch's compiled loop: chained LM solves of many targets, each with its seeded random restarts.

:func:`solve_block` is a worker's whole job in one compiled call: it takes
its rows' targets and clamped starts in the space-filling order
(:func:`gather`), then solves them (a thread needing the GIL between two
calls would wait for it while the caller's thread runs pydrake).

:func:`lm_counted` solves rows of targets in one compiled call (no GIL
needed): within segments each target starts from the answer of the last
converged target before it, then from its own start, and a target whose
kernel error is still above the restart threshold gets rounds of random
restarts there and then, in the same call (in the worker thread of a batch,
beside the verification), not in later rounds of the calling thread.

A restart's start depends only on the seed, the target's index and the
round (:func:`restart_start`): the joints are uniform within the limits
([-pi, pi] where a joint has none), drawn from a counter-based stream
(SplitMix64's output function of a key made from the three), so the
answers depend neither on the threads nor on which other targets failed.

One source, two backends, as ``ik._chain_kernel``: the integer arithmetic
runs on 64-bit unsigned numbers under numba and on masked Python integers
without it, the same bits in both.
"""

from __future__ import annotations

import weakref

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel

_NUMBA = chain_kernel.BACKEND == "numba"
_U = np.uint64 if _NUMBA else int
_M = _U(0xFFFFFFFFFFFFFFFF)
_GOLDEN = _U(0x9E3779B97F4A7C15)
_C1, _C2 = _U(0xBF58476D1CE4E5B9), _U(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = _U(30), _U(27), _U(31), _U(11)
_ONE = _U(1)
_UNIT = 2.0**-53
_SPANS: "weakref.WeakKeyDictionary[object, np.ndarray]" = weakref.WeakKeyDictionary()  # per solver, read only


def _mix(z):
    """SplitMix64's output function of a 64-bit integer."""
    z = ((z ^ (z >> _S30)) * _C1) & _M
    z = ((z ^ (z >> _S27)) * _C2) & _M
    return z ^ (z >> _S31)


def seed_key(seed: int) -> np.ndarray:
    """The key of ``seed``'s restart stream, as ``lm_counted`` takes it (a 1-array of uint64)."""
    z = int(seed) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
    return np.array([z ^ (z >> 31)], dtype=np.uint64)


def restart_plan(solver, rounds: int, tolerance_m: float, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``lm_counted``'s restart arguments ``(span, redo, key)`` for ``rounds`` restarts below ``tolerance_m``.

    ``solver``: the model's ``ik._fast.FastSolver`` (its start box, the
    ``random_configurations`` box: within the limits, [-pi, pi] where none).
    """
    span = _SPANS.get(solver)
    if span is None:
        cols = solver.columns
        span = _SPANS[solver] = np.ascontiguousarray(np.vstack([solver.start_lo[cols], solver.start_span[cols]]))
    redo = np.array([max(0, int(rounds)), tolerance_m * tolerance_m, 1.0 if solver.limited else 0.0])
    return span, redo, seed_key(seed)


def restart_start(key, target, round_, span, limits, limited, q):
    """Fill ``q`` (n,) with restart ``round_`` of target ``target``: ``span[0] + span[1] u`` per column.

    ``u`` uniform in [0, 1) (53 bits) from the counter-based stream of
    ``key`` (``seed_key``), then clamped to the chain's ``limits`` if ``limited``.
    """
    h = _mix((_U(key) + _U(target + 1) * _GOLDEN) & _M)
    h = _mix((h + _U(round_ + 1) * _GOLDEN) & _M)
    for c in range(q.shape[0]):
        u = (_mix((h + _U(c + 1) * _GOLDEN) & _M) >> _S11) * _UNIT
        v = span[0, c] + span[1, c] * u
        if limited:
            v = min(max(v, limits[0, c]), limits[1, c])
        q[c] = v


def lm_counted(geom, limits, P, Q0, Q, out, work, settings, segment, progress, stop, ids, span, redo, key, spare):
    """``chain_kernel.lm_run`` for every row into ``Q``, chained within segments; ``progress[0]`` = rows done.

    No segment starting at or past row ``stop[0]`` is begun (read at each segment's start: another
    thread may lower it while this runs, to take the rows from there on itself); ``stop[1]`` is set
    to 1 when this call has written its last row (another thread need not wait for the call's return).

    Rows are cut into segments of ``segment`` rows (from row 0 of these arrays).
    The first row of a segment starts from its own start ``Q0[k]``; a later row
    starts from the answer of the last row before it in the segment that
    converged (|e_p|^2 <= ``settings[3]``), and if that warm start does not
    converge, again from its own start.  ``segment`` 1: every row from its own
    start.  A row whose |e_p|^2 is then still above ``redo[1]`` gets up to
    ``redo[0]`` restarts from ``restart_start(key, ids[k], r, span, ...)``
    (solved in ``spare`` (n,); ``redo[2]`` 1.0: clamped to the chain's
    limits), keeping the lowest error, until one is within ``redo[1]``
    (``restart_plan``).  ``out`` (rows, 4): |e_p|^2, |e_R|^2, steps, starts used.
    """
    n = Q.shape[1]
    converged2 = settings[3]
    rounds, redo2, limited = int(redo[0]), redo[1], redo[2] != 0.0
    views = chain_kernel.work_views(work, n, geom.shape[0] - 1)
    lo, hi = limits[0], limits[1]
    last = -1
    for k in range(P.shape[0]):
        if k % segment == 0:
            if k >= stop[0]:
                break
            last = -1
        steps = 0
        starts = 1
        if last >= 0:
            for c in range(n):
                Q[k, c] = Q[last, c]
            ep2, er2, steps = chain_kernel.lm_run_views(geom, lo, hi, P[k], Q[k], views, settings)
            if not ep2 <= converged2:
                starts = 2
                for c in range(n):
                    Q[k, c] = Q0[k, c]
                ep2, er2, more = chain_kernel.lm_run_views(geom, lo, hi, P[k], Q[k], views, settings)
                steps += more
        else:
            for c in range(n):
                Q[k, c] = Q0[k, c]
            ep2, er2, steps = chain_kernel.lm_run_views(geom, lo, hi, P[k], Q[k], views, settings)
        for r in range(rounds):
            if ep2 <= redo2:
                break
            restart_start(key[0], ids[k], r, span, limits, limited, spare)
            e2, r2, more = chain_kernel.lm_run_views(geom, lo, hi, P[k], spare, views, settings)
            steps += more
            starts += 1
            if e2 < ep2 or not ep2 == ep2:  # the lower error kept (a NaN never kept over a number)
                ep2, er2 = e2, r2
                for c in range(n):
                    Q[k, c] = spare[c]
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = ep2, er2, steps, starts
        if ep2 <= converged2:
            last = k
        progress[0] = k + 1
    stop[1] = 1


def gather(P0, S, order, columns, lo, hi, limits, limited, start, end, P, Qc):
    """Rows ``start ... end - 1`` in solving order: ``P[k] = P0[order[k]]``, ``Qc[k]`` its start's chain columns.

    The start clamped as ``np.clip`` does, first to the arm's limits ``lo``,
    ``hi`` (plant positions), then, if ``limited``, to the chain's ``limits``.
    """
    for k in range(start, end):
        i = order[k]
        P[k, 0], P[k, 1], P[k, 2] = P0[i, 0], P0[i, 1], P0[i, 2]
        for c in range(Qc.shape[1]):
            j = columns[c]
            v = clamp(S[i, j], lo[j], hi[j])
            Qc[k, c] = clamp(v, limits[0, c], limits[1, c]) if limited else v


def clamp(v, lo, hi):
    """``np.clip`` of one value: NaN stays, and ``max`` then ``min`` as numpy's (signed zeros too)."""
    if not v != v:
        v = v if v > lo else lo
    if not v != v:
        v = v if v < hi else hi
    return v


def solve_block(
    P0,
    S,
    order,
    columns,
    q_lo,
    q_hi,
    limited,
    gather_end,
    geom,
    limits,
    P,
    Qc,
    Q,
    out,
    work,
    settings,
    segment,
    progress,
    stop,
    ids,
    span,
    redo,
    key,
    spare,
    lo,
    hi,
):
    """A worker's rows ``lo ... hi - 1`` in one call: ``gather`` rows ``lo ... gather_end - 1`` (none when
    ``gather_end <= lo``: ``P`` and ``Qc`` are filled already), then ``lm_counted`` over the rows' slices."""
    if gather_end > lo:
        gather(P0, S, order, columns, q_lo, q_hi, limits, limited, lo, gather_end, P, Qc)
    lm_counted(
        geom,
        limits,
        P[lo:hi],
        Qc[lo:hi],
        Q[lo:hi],
        out[lo:hi],
        work,
        settings,
        segment,
        progress,
        stop,
        ids[lo:hi],
        span,
        redo,
        key,
        spare,
    )


if _NUMBA:
    import numba

    _mix = numba.njit(cache=True, nogil=True, inline="always")(_mix)
    restart_start = numba.njit(cache=True, nogil=True)(restart_start)
    lm_counted = numba.njit(**chain_kernel.NO_REFCOUNTS)(lm_counted)  # no reference counts: as lm_run
    clamp = numba.njit(cache=True, nogil=True, inline="always")(clamp)
    gather = numba.njit(**chain_kernel.NO_REFCOUNTS)(gather)
    solve_block = numba.njit(**chain_kernel.NO_REFCOUNTS)(solve_block)
