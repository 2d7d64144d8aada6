"""The chain kernel over many configurations at once: tool positions, and LM solves off the main thread.

* :func:`tip_positions` -- the tool point of the packed chain at every row of
  a batch of plant positions, in one compiled loop (``chain_kernel.fk_jacobian``
  per row): the multi-start's start score (Eq. 5) costs ~0.4 us a sampled
  point instead of a numpy walk (~0.16 ms a call, ~3 us a point in batches).
* :func:`joint_distances` -- wrapped joint-space distances between two sets
  of configurations (the multi-start's start filters and merge).
* :class:`BackgroundSolve` -- the LM solves of a batch, one compiled call
  per worker thread (threads kept for the process, ``_pool``; the kernel
  releases the GIL), written where they stay and handed over as ranges of
  rows as they finish, so the caller verifies them by Drake forward
  kinematics while the kernel solves the next ones; the caller's thread
  solves the first run itself meanwhile.  Given the space-filling order, each
  thread takes its own targets and clamped starts in it (``ik._batch_kernel.gather``).  The
  answers do not depend on when they are handed over: the segments are fixed
  by the targets, and a row is final once counted done.
  :func:`solve_in_background` hands the same runs over as copies.
The batch's order and its way back are ``ik._batch_order``'s.

All run the chain kernel's compiled source (plain Python without numba, as ``ik._fast``).
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.ik._batch_kernel import lm_counted, restart_plan, solve_block
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.ik._packed_chain import kernel_settings, work_buffer

_TWO_PI = 2.0 * math.pi
_POLL_S = 20e-6
"""How long the verifying thread waits when no run is ready (Linux's 50 us timer slack makes it ~70 us: ~25 targets solved)."""

_POOL: list[tuple[int, ThreadPoolExecutor]] = []  # (threads, the executor): at most one
_POOL_LOCK = threading.Lock()


def _pool(workers: int) -> ThreadPoolExecutor:
    """The process's kept LM worker threads, at least ``workers`` of them (started at first use).

    A thread started per batch cost ~0.1-0.2 ms before its first solve, the
    time of ~50 targets; a kept thread takes a job in ~20 us.  The threads are
    idle between batches (blocked on the executor's queue, no CPU).
    """
    with _POOL_LOCK:
        if not _POOL or _POOL[0][0] < workers:
            if _POOL:
                _POOL.pop()[1].shutdown(wait=False)  # its running jobs finish; its threads then end
            _POOL.append((workers, ThreadPoolExecutor(max_workers=workers, thread_name_prefix="hyperik-batch-lm")))
        return _POOL[0][1]


def _tip_positions(geom, Q, out, J, aw, ow, pose):
    """Fill ``out`` (N, 3) with the tool point at each row of chain positions ``Q`` (N, n)."""
    for k in range(Q.shape[0]):
        chain_kernel.fk_jacobian(geom, Q[k], 3, 1.0, J, aw, ow, pose)
        out[k, 0], out[k, 1], out[k, 2] = pose[0], pose[1], pose[2]


def _joint_distances(A, B, wrap, out):
    """Fill ``out`` (len(A), len(B)) with distances between rows; columns with ``wrap`` 1.0 wrap to [-pi, pi]."""
    n = A.shape[1]
    for a in range(A.shape[0]):
        for b in range(B.shape[0]):
            s = 0.0
            for k in range(n):
                d = A[a, k] - B[b, k]
                if wrap[k] != 0.0:
                    d -= _TWO_PI * round(d / _TWO_PI)
                s += d * d
            out[a, b] = math.sqrt(s)


if chain_kernel.BACKEND == "numba":
    import numba

    _tip_positions = numba.njit(**chain_kernel.NO_REFCOUNTS)(_tip_positions)
    _joint_distances = numba.njit(cache=True, nogil=True)(_joint_distances)


def tip_positions(model, Q: np.ndarray) -> np.ndarray:
    """Tool point positions (N, 3) in metres of plant positions ``Q`` (N, nq), by the compiled chain kernel.

    A screening figure (the start score of the multi-start), not a verification:
    answers are verified by Drake forward kinematics.
    """
    solver = fast_solver(model)
    Q = np.asarray(Q, dtype=float).reshape(-1, solver.nq)
    Qc = np.ascontiguousarray(Q if solver.identity else Q[:, solver.columns])
    m = len(solver.chain.axes)
    out = np.empty((len(Qc), 3))
    _tip_positions(solver.geom, Qc, out, np.zeros((6, solver.n)), np.zeros((3, m)), np.zeros((3, m)), np.zeros(12))
    return out


def joint_distances(A: np.ndarray, B: np.ndarray, continuous: np.ndarray) -> np.ndarray:
    """Joint-space distances (len(A), len(B)) between the rows of ``A`` and ``B``, compiled.

    A ``continuous`` column (a joint without limits) has its difference wrapped
    by d - 2 pi round(d / 2 pi), into [-pi, pi] (a distance has no sign).
    """
    A = np.ascontiguousarray(A, dtype=float).reshape(-1, len(continuous))
    B = np.ascontiguousarray(B, dtype=float).reshape(-1, len(continuous))
    out = np.empty((len(A), len(B)))
    _joint_distances(A, B, np.asarray(continuous, dtype=float), out)
    return out


def _prepared(model, P, Q0, max_iterations, converge_m, own=False):
    """The solver, contiguous targets, chain starts (clamped to the limits) and the kernel's settings.

    ``own``: ``Q0`` may be clamped in place (a float array the caller made for this).
    """
    solver = fast_solver(model)
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    Q = (np.asarray if own else np.array)(Q0, dtype=float).reshape(len(P), solver.nq)
    Qc = np.ascontiguousarray(Q if solver.identity else Q[:, solver.columns])
    if solver.limited:
        np.clip(Qc, solver.limits[0], solver.limits[1], out=Qc)
    settings = kernel_settings(3, solver.orientation_weight_m, int(max_iterations), converge_m, 0.0, solver.lam2)
    return solver, P, Qc, settings


def solve_chained(
    model,
    P: np.ndarray,
    Q0: np.ndarray,
    *,
    max_iterations: int,
    converge_m: float,
    segment: int = 1,
    restarts: int = 0,
    tolerance_m: float = 0.0,
    seed: int = 0,
    ids: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """LM solves of targets ``P`` (N, 3) in this thread, chained within segments (``lm_counted``).

    ``restarts``: a target whose kernel error is still above ``tolerance_m``
    gets up to that many seeded random restarts (``ik._batch_kernel``: the
    stream of ``seed`` and the target's index, ``ids[k]``, default ``k``).

    Returns ``(q, err, iterations, starts)``: plant positions (N, nq), the
    kernel's position errors (m), steps and starts used per target.
    """
    q, out = chained_rows(
        model,
        P,
        Q0,
        max_iterations=max_iterations,
        converge_m=converge_m,
        segment=segment,
        restarts=restarts,
        tolerance_m=tolerance_m,
        seed=seed,
        ids=ids,
    )
    return q, np.sqrt(out[:, 0]), out[:, 2].astype(np.int64), out[:, 3].astype(np.int64)


def chained_rows(
    model,
    P: np.ndarray,
    Q0: np.ndarray,
    *,
    max_iterations: int,
    converge_m: float,
    segment: int = 1,
    restarts: int = 0,
    tolerance_m: float = 0.0,
    seed: int = 0,
    ids: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """:func:`solve_chained`'s solves as the kernel leaves them: ``(q (N, nq), rows (N, 4))``, a row
    |e_p|^2, |e_R|^2, steps, starts (``BackgroundSolve.out``'s layout)."""
    solver, P, Qc, settings = _prepared(model, P, Q0, max_iterations, converge_m)
    Q, out = np.empty_like(Qc), np.zeros((len(P), 4))
    m = len(solver.chain.axes)
    ids = np.arange(len(P), dtype=np.int64) if ids is None else np.ascontiguousarray(ids, dtype=np.int64)
    lm_counted(
        solver.geom,
        solver.limits,
        P,
        Qc,
        Q,
        out,
        work_buffer(solver.n, m),
        settings,
        max(1, int(segment)),
        np.zeros(1, dtype=np.int64),
        np.array([len(P), 0], dtype=np.int64),
        ids,
        *restart_plan(solver, restarts, tolerance_m, seed),
        np.empty(solver.n),
    )
    return (Q if solver.identity else _to_plant(solver, Q)), out


class BackgroundSolve:
    """LM solves of targets ``P`` (N, 3) from plant starts ``Q0`` (N, nq) in kept worker threads, into arrays.

    Each of ``workers`` kept threads (``_pool``) makes one compiled call over
    its own contiguous block of targets (no GIL needed until it returns; blocks
    are whole segments of ``segment`` targets, chained as ``lm_counted`` says,
    so the answers do not depend on the number of workers) and counts the
    targets it has done.  The first ``here`` targets (rounded up to whole
    segments) are solved in the caller's thread when :meth:`runs` starts,
    while the workers start, and handed over first.

    The answers are written where they stay (no copy per hand-over): a row of
    ``q`` (plant positions, N x nq) and of ``out`` (N x 4: squared position
    error, squared orientation error, steps, starts used) is final once
    handed over (the kernel never writes a target's row after counting it
    done).  ``own``: ``Q0`` is this object's to clamp in place (no copy).

    ``order``: ``P`` and ``Q0`` are in target order and row ``k`` solves
    target ``order[k]``, its start clamped to the arm's limits (as
    ``np.clip``), then to the chain's; each thread gathers its own rows
    (``ik._batch_kernel.gather``, compiled), so the caller's thread does not.  ``self.P``:
    the targets in solving order (complete once every run is handed over).
    ``restarts``, ``tolerance_m``, ``seed``: each target's seeded restarts, as
    :func:`solve_chained` (the target's index: ``order[k]``, else ``k``).
    """

    def __init__(
        self,
        model,
        P: np.ndarray,
        Q0: np.ndarray,
        *,
        max_iterations: int,
        converge_m: float,
        workers: int = 1,
        segment: int = 1,
        here: int = 0,
        own: bool = False,
        order: np.ndarray | None = None,
        restarts: int = 0,
        tolerance_m: float = 0.0,
        seed: int = 0,
    ):
        if order is None:
            solver, self.P, self._Qc, self._settings = _prepared(model, P, Q0, max_iterations, converge_m, own=own)
        else:
            solver = fast_solver(model)
            self._P0 = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
            self._S = np.ascontiguousarray(Q0, dtype=float).reshape(len(self._P0), solver.nq)
            self.P, self._Qc = np.empty_like(self._P0), np.empty((len(self._P0), solver.n))
            self._settings = kernel_settings(
                3, solver.orientation_weight_m, int(max_iterations), converge_m, 0.0, solver.lam2
            )
        self._order = None if order is None else np.ascontiguousarray(order, dtype=np.int64)
        self._solver, self._m, N = solver, len(solver.chain.axes), len(self.P)
        self._ids = self._order if self._order is not None else np.arange(N, dtype=np.int64)
        self._plan = restart_plan(solver, restarts, tolerance_m, seed)
        self.segment = segment = max(1, int(segment))
        self._Q = np.empty_like(self._Qc)  # chain positions, written by the kernel
        self.q = self._Q if solver.identity else np.empty((N, solver.nq))
        self.out = np.zeros((N, 4))
        self.first = min(N, -(-max(0, int(here)) // segment) * segment)  # the caller's own: whole segments
        segments = -(-(N - self.first) // segment)
        parts = max(1, min(int(workers), segments))  # blocks of whole segments, as even as integers allow
        bounds = [min(N, self.first + (segments * i // parts) * segment) for i in range(parts + 1)]
        self.blocks = [(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:]) if hi > lo]
        self._progress = np.zeros(len(self.blocks) + 1, dtype=np.int64)  # done per block; the last: the caller's
        # Per block, the row (from the block's start) at which its worker begins no more segments: lowered
        # when the caller's thread takes the block's last segments (``steal``); the last: the caller's own.
        # Per row a second column: 1 once the worker wrote its last row (``lm_counted``).
        self._stop = np.array([[hi - lo, 0] for lo, hi in self.blocks] + [[N, 0]], dtype=np.int64)
        self.stolen = 0  # rows the caller's thread solved from the workers' blocks
        self.overlap = 0  # of those, rows a worker had begun too (read its stop late): handed again at the end

    def _run(self, b: int, lo: int, hi: int) -> None:
        solver = self._solver
        gathered = self._order is not None
        # One compiled call, gathering included: a thread that needs the GIL between two calls waits
        # for it while the caller's thread runs pydrake (0.3-0.5 ms seen at a batch's start).
        solve_block(
            self._P0 if gathered else self.P,
            self._S if gathered else self._Qc,
            self._order if gathered else self._ids,
            solver.columns,
            solver.q_lower,
            solver.q_upper,
            solver.limited,
            min(hi, lo + int(self._stop[b, 0])) if gathered else lo,  # not the rows the caller's thread took already
            solver.geom,
            solver.limits,
            self.P,
            self._Qc,
            self._Q,
            self.out,
            work_buffer(solver.n, self._m),
            self._settings,
            self.segment,
            self._progress[b : b + 1],
            self._stop[b],
            self._ids,
            *self._plan,
            np.empty(solver.n),
            lo,
            hi,
        )

    def _handed(self, s: int, e: int) -> tuple[int, int]:
        if not self._solver.identity:
            self.q[s:e] = self._solver.q_fixed
            self.q[s:e, self._solver.columns] = self._Q[s:e]
        return s, e

    def runs(self, least: int = 1, *, steal: bool = False) -> Iterator[tuple[int, int]]:
        """Start the workers; yield ``(start, end)`` of every finished run of targets when asked for the next.

        Each target once (in order within a block, unless ``steal``); the
        caller's thread verifies answers while the workers solve.  A run is
        handed over once it holds ``least`` targets (or its block is done): the
        caller's cost per run is paid over that many.  ``steal``: when no run
        is ready, the caller's thread solves the last segment of the block
        whose worker is farthest from it (with a whole segment between, that
        worker never begins it: ``lm_counted``'s stop) and hands it over,
        instead of waiting: the two threads share the solves when the kernel
        is the slower part.  Should a worker still have begun a taken segment,
        those rows (solved the same by both) are handed over again once it
        has ended (``overlap`` counts them).  A worker's exception is raised here.
        """
        blocks, progress = self.blocks, self._progress
        pool = _pool(len(blocks)) if blocks else None
        jobs: list[Future] = [pool.submit(self._run, b, lo, hi) for b, (lo, hi) in enumerate(blocks)] if pool else []
        complete = False
        try:
            if self.first:
                self._run(len(blocks), 0, self.first)
                yield self._handed(0, self.first)
            handed = [0] * len(blocks)
            ends = [hi for _, hi in blocks]  # a worker's rows end here; the caller's thread took the rest
            while any(lo + h < e for (lo, _), h, e in zip(blocks, handed, ends)):
                fresh = False
                for b, (lo, _) in enumerate(blocks):
                    done = min(int(progress[b]), ends[b] - lo)
                    if done - handed[b] >= least or (done > handed[b] and lo + done >= ends[b]):
                        fresh = True
                        s, e = lo + handed[b], lo + done
                        handed[b] = done
                        yield self._handed(s, e)
                if not fresh:
                    errors = [j.exception() for j in jobs if j.done()]
                    error = next((x for x in errors if x is not None), None)
                    if error is not None:
                        raise error
                    taken = self._steal(ends) if steal else None
                    if taken is not None:
                        yield taken
                    else:
                        time.sleep(_POLL_S)  # lets the workers run; they need no GIL until they return
            for b, (lo, _) in enumerate(blocks):
                # The worker's last row written (its flag), or its job ended: not the job's return, which
                # waits for the GIL and then wakes this thread (~0.1-0.2 ms at a batch's end).
                while not self._stop[b, 1] and not jobs[b].done():
                    time.sleep(0)
                error = jobs[b].exception() if jobs[b].done() else None
                if error is not None:
                    raise error
                over = lo + int(progress[b]) - ends[b]
                if over > 0:
                    self.overlap += over
                    yield self._handed(ends[b], ends[b] + over)
            complete = True
        finally:
            if not complete:
                for j in jobs:
                    j.exception()  # waits for the job: a generator closed early still ends its workers' solves

    def _steal(self, ends: list[int]) -> tuple[int, int] | None:
        """Solve here the last segment of the block whose worker is farthest from it; its range, or None."""
        seg, best = self.segment, None
        for b, (lo, _) in enumerate(self.blocks):
            begun = lo + (int(self._progress[b]) // seg + 1) * seg  # the end of the worker's current segment
            s = lo + ((ends[b] - lo - 1) // seg) * seg  # the start of the block's last segment left
            if s >= begun + seg and (best is None or s - begun > best[2]):
                best = (b, s, s - begun)
        if best is None:
            return None
        b, s, _ = best
        e, ends[b] = ends[b], s
        self._stop[b, 0] = s - self.blocks[b][0]  # the worker begins no segment from s on
        self._run(len(self.blocks), s, e)
        self.stolen += e - s
        return self._handed(s, e)


def solve_in_background(
    model,
    P: np.ndarray,
    Q0: np.ndarray,
    *,
    max_iterations: int,
    converge_m: float,
    workers: int = 1,
    segment: int = 1,
    least: int = 1,
    here: int = 0,
) -> Iterator[tuple[int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """:class:`BackgroundSolve`'s runs as copies: the LM solves handed back as they finish.

    Yields:
        ``(start, q, err, iterations, starts)``: targets ``start ... start + len(q) - 1``
        done, each target once (in order within a block): plant
        positions (a copy, taken after the target was done), the kernel's own
        position error (m), its steps and the starts it used.  Each block has its own work
        buffer: the model's ``FastSolver`` stays free for the caller.
    """
    solve = BackgroundSolve(
        model, P, Q0, max_iterations=max_iterations, converge_m=converge_m, workers=workers, segment=segment, here=here
    )
    out = solve.out
    for s, e in solve.runs(least):
        yield s, solve.q[s:e].copy(), np.sqrt(out[s:e, 0]), out[s:e, 2].astype(np.int64), out[s:e, 3].astype(np.int64)


def _to_plant(solver, Qc: np.ndarray) -> np.ndarray:
    """Plant positions of chain rows: off-chain entries at their held or default values."""
    Q = np.empty((len(Qc), solver.nq))
    Q[:] = solver.q_fixed
    Q[:, solver.columns] = Qc
    return Q
