"""The local solves of a multi-start round and their merge into distinct solutions (``ik._multistart``).

:class:`Collector` takes the starts of a round, all chosen before any of them
runs, and merges their answers in start order:

* with a kernel local solver (``lm``, ``auto``: ``solve_ik`` would run the
  chain kernel first) the round's starts go to the compiled kernel in one call
  (``ik._fast.lm_solve_many``, the same solve ``solve_ik`` makes from each
  start) and are scored in one call; every answer then passes the one
  acceptance (``ik._acceptance.accept_at``: its Drake FK is the answer's
  verification, one forward kinematics per answer) before it is merged or kept;
* any other local solver, and every start whose kernel answer does not verify,
  goes through ``solve_ik`` one start at a time (SNOPT, IPOPT or Nelder-Mead,
  and the kernel's fallbacks).

An answer within ``distinct_rad`` of a solution already kept is merged into
it; every answer merged or kept passes the one acceptance (``ik._acceptance.accept``:
Drake FK position, limits) and the caller's ``accept`` when given (the
obstacle work's clearance), as in ``solve_ik``.

:func:`pick_starts` is the start filter of a multi-start round (Sect. 2.4.2),
compiled with the chain kernel when numba is there.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.ik._acceptance import Task, accept_at
from drake_hyperik.ik._chain_batch import joint_distances
from drake_hyperik.ik._fast import fast_solver, lm_solve_many
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import solve_ik

KERNEL_LOCAL = ("lm", "auto")
"""Local solvers whose ``solve_ik`` runs the chain kernel first (in ``first`` mode, no approach axis)."""


@dataclasses.dataclass
class StartRecord:
    """One local solve: where it started and where it went.

    Attributes:
        q_start: Start point (rad).
        f_start_mm2: Its score f = D^2 (+ penalties) in mm^2.
        q_end: Where the local solve ended (rad).
        f_end_mm2: f there, mm^2 (after the Gauss-Newton polish of ``solve_ik``).
        solution: Index into ``MultiStartResult.solutions``, or -1 if not verified.
        f_converged_mm2: f = D^2 (Eq. 5, mm^2) at the local solver's own answer,
            before polishing: the converged objective the paper plots (Fig. 8).
    """

    q_start: np.ndarray
    f_start_mm2: float
    q_end: np.ndarray
    f_end_mm2: float
    solution: int
    f_converged_mm2: float | None = None


def converged_f_mm2(result: IkResult) -> float:
    """f = D^2 (Eq. 5, mm^2) at the local solver's answer before polishing (after it, if not recorded)."""
    e = result.error_before_polish_m if result.error_before_polish_m is not None else result.error_m
    return float((e * 1000) ** 2)


def continuous_mask(arm) -> np.ndarray:
    """Per joint: True where it has no limits (its distance wraps)."""
    return ~(np.isfinite(arm.q_lower) | np.isfinite(arm.q_upper))


_LOCAL_OPTIONS: dict[str, IkOptions] = {}  # read only, as solve_ik's default options


def _local_options(ik_options: IkOptions | None, local_solver: str) -> IkOptions:
    """The options of one local solve: ``ik_options`` (default ``IkOptions()``) with the local solver, one start."""
    if ik_options is None:
        cached = _LOCAL_OPTIONS.get(local_solver)
        if cached is None:
            cached = _LOCAL_OPTIONS[local_solver] = _local_options(IkOptions(), local_solver)
        return cached
    return dataclasses.replace(ik_options, solver=local_solver, solve_type="first", max_attempts=1)


class Collector:
    """Runs local solves and merges their answers into distinct solutions.

    Attributes:
        solutions: The distinct verified solutions, in the order found.
        records: One :class:`StartRecord` per local solve, in start order.
    """

    def __init__(self, model, p, options, seed, score, accept_q, ik_options, local=None):
        self.model, self.p, self.options, self.seed = model, p, options, seed
        self.score, self.accept_q, self.local = score, accept_q, local
        self.ik_options = _local_options(ik_options, options.local_solver)
        self.task = Task(np.asarray(p, dtype=float), tolerance_m=self.ik_options.tolerance_m)
        self.kernel = options.local_solver in KERNEL_LOCAL and self.ik_options.approach_axis is None
        solver = fast_solver(model)
        self.continuous, self.joint_names = solver.continuous, solver.joint_names
        self._program = None
        self.solutions: list[IkResult] = []
        self.records: list[StartRecord] = []

    @property
    def program(self):
        """The local solver's program, built on first use (a kernel round may never need it)."""
        if self._program is None:
            self._program = build_ik(self.model, self.ik_options)
        return self._program

    def found(self) -> np.ndarray:
        """The kept solutions' joints, (k, n)."""
        if not self.solutions:
            return np.empty((0, len(self.continuous)))
        return np.array([s.q for s in self.solutions])

    def solve(self, q_start: np.ndarray, f_start: float) -> StartRecord:
        """One local solve from ``q_start`` (score ``f_start``), merged."""
        return self.solve_round(np.asarray(q_start, dtype=float)[None, :], np.array([f_start]))[0]

    def solve_round(self, starts: np.ndarray, f_starts: np.ndarray) -> list[StartRecord]:
        """Local solves from every row of ``starts``, merged in row order."""
        if not self.kernel:
            return [self._record(q, f, self._solve_ik(q)) for q, f in zip(starts, f_starts)]
        t0 = time.perf_counter()
        k = len(starts)
        P = np.empty((k, 3))
        P[:] = self.p
        Q, raw, steps = lm_solve_many(self.model, P, starts, max_iterations=100, converge_m=1e-13)
        f_end, share = self.score(Q).tolist(), (time.perf_counter() - t0) / k
        # Distances of every answer to every kept solution (a column each) and to each other.
        columns = joint_distances(self.found(), Q, self.continuous).tolist()
        among = joint_distances(Q, Q, self.continuous).tolist()
        raw, steps, f_starts = raw.tolist(), steps.tolist(), np.asarray(f_starts, dtype=float).tolist()
        records = []
        for i in range(k):
            q = Q[i]
            # The one acceptance (Drake FK, limits; the caller's check) of every answer, merged or kept.
            ok, figures, tip, err = self.accepts_at(q)
            index = self._nearest_of(columns, i) if ok else -2
            if index == -1:  # a new solution
                r = self._kernel_result(q, tip, err, raw[i], steps[i], share, figures)
                index = self._keep(r, columns, among[i])
            if index < 0:  # not verified: solve_ik from this start (the kernel's fallbacks)
                r = self._solve_ik(starts[i])
                records.append(self._record(starts[i], f_starts[i], r))
                if len(columns) < len(self.solutions):  # it found a new solution
                    columns.append(joint_distances(r.q, Q, self.continuous)[0].tolist())
                continue
            rec = StartRecord(
                q_start=np.array(starts[i]),
                f_start_mm2=f_starts[i],
                q_end=q,
                f_end_mm2=f_end[i],
                solution=index,
                f_converged_mm2=(raw[i] * 1000) ** 2,
            )
            self.records.append(rec)
            records.append(rec)
        return records

    def _nearest_of(self, columns: list, i: int) -> int:
        """The kept solution nearest to answer ``i`` (``columns[s][i]``: its distance to solution s) if within
        ``distinct_rad``, else -1."""
        if not columns:
            return -1
        d = [c[i] for c in columns]
        nearest = d.index(min(d))
        return nearest if d[nearest] <= self.options.distinct_rad else -1

    def _keep(self, r: IkResult, columns: list, column: list) -> int:
        """Keep ``r`` as a new solution (``column``: the round's answers' distances to it); its index."""
        self.solutions.append(r)
        columns.append(column)
        return len(self.solutions) - 1

    def _nearest(self, q: np.ndarray) -> int:
        """The kept solution within ``distinct_rad`` of ``q`` (the nearest), else -1."""
        return self._nearest_of(joint_distances(self.found(), q, self.continuous).tolist(), 0)

    def _kernel_result(self, q, tip, err, raw, steps, share, figures) -> IkResult:
        """The ``IkResult`` of a kernel answer that passed the acceptance (``figures``: its figures)."""
        figures.update({"stopped_by": "first_verified", "time_is_batch_share": True})
        return IkResult(
            target_m=self.p,
            q=q,
            success=True,
            error_m=err,
            tip_m=tip,
            solver="lm",
            iterations=steps,
            attempts=1,
            solve_time_s=share,
            seed=self.seed,
            error_before_polish_m=raw,
            checks=figures,
            joint_names=self.joint_names,
            solver_requested=self.options.local_solver,
        )

    def _solve_ik(self, q_start: np.ndarray) -> IkResult:
        """``solve_ik`` (or the caller's ``local``) from ``q_start``; a success passes the one acceptance too."""
        if self.local is not None:  # among obstacles: a local solve that keeps clear of them
            r = self.local(q_start, self.seed)
            if r.success:  # the caller's solve went through its acceptance; the position's too
                ok, figures = self.accepts(r.q)
                r.success = ok
                r.checks = {**figures, **r.checks}
            return r
        return solve_ik(
            self.model,
            self.p,
            options=self.ik_options,
            program=self.program,
            seed=self.seed,
            q_seed=q_start,
            accept=self.accepts,
        )

    def accepts(self, q: np.ndarray) -> tuple[bool, dict]:
        """The one acceptance (``ik._acceptance.accept``: Drake FK position, limits), then the caller's."""
        return self.accepts_at(q)[:2]

    def accepts_at(self, q: np.ndarray) -> tuple[bool, dict, np.ndarray | None, float]:
        """``accepts`` with the tip and position error of its Drake FK (``ik._acceptance.accept_at``)."""
        ok, figures, tip, err = accept_at(self.model, q, self.task)
        if ok and self.accept_q is not None:
            ok, extra = self.accept_q(q)
            figures.update(extra)
        return ok, figures, tip, err

    def _record(self, q_start, f_start, r: IkResult) -> StartRecord:
        """Merge one ``solve_ik`` answer and record its start."""
        index = -1
        if r.success:
            index = self._nearest(r.q)
            if index < 0:
                self.solutions.append(r)
                index = len(self.solutions) - 1
        f_end = float(self.score(r.q[None, :])[0])
        rec = StartRecord(
            q_start=np.array(q_start),
            f_start_mm2=float(f_start),
            q_end=r.q,
            f_end_mm2=f_end,
            solution=index,
            f_converged_mm2=converged_f_mm2(r),
        )
        self.records.append(rec)
        return rec


_TWO_PI = 2.0 * math.pi


def _within(X, i, Y, j, wrap, r, r2_out):
    """Whether rows ``X[i]`` and ``Y[j]`` lie closer than ``r`` (wrapped distance, as ``joint_distances``).

    The sum of squares stops as soon as it exceeds ``r2_out`` (a bound a little
    above r^2): the distance is then certainly >= r, so the answer is the
    full distance's ``< r`` without summing every joint.
    """
    s = 0.0
    for k in range(X.shape[1]):
        d = X[i, k] - Y[j, k]
        if wrap[k] != 0.0:
            d -= _TWO_PI * round(d / _TWO_PI)
        s += d * d
        if s > r2_out:
            return False
    return math.sqrt(s) < r


def _pick(X, f, found, started, wrap, r, room, picked):
    """Fill ``picked`` with the rows of ``X`` chosen as starts; their count (see :func:`pick_starts`)."""
    r2_out = r * r * (1.0 + 1e-9)
    count = 0
    for i in range(X.shape[0]):
        if count >= room:
            break
        free = True
        for j in range(i):  # a better point within r (``X`` is in score order)
            if f[j] < f[i] and _within(X, i, X, j, wrap, r, r2_out):
                free = False
                break
        if free:
            for j in range(found.shape[0]):
                if _within(X, i, found, j, wrap, r, r2_out):
                    free = False
                    break
        if free:
            for j in range(started.shape[0]):
                if _within(X, i, started, j, wrap, r, r2_out):
                    free = False
                    break
        if free:
            for c in range(count):
                if _within(X, i, X, picked[c], wrap, r, r2_out):
                    free = False
                    break
        if free:
            picked[count] = i
            count += 1
    return count


if chain_kernel.BACKEND == "numba":
    import numba

    _within = numba.njit(cache=True, nogil=True)(_within)
    _pick = numba.njit(cache=True, nogil=True)(_pick)


def pick_starts(
    X: np.ndarray, f: np.ndarray, found: np.ndarray, started: np.ndarray, continuous: np.ndarray, r: float, room: int
) -> list[int]:
    """The start filter of a multi-start round: the rows of ``X`` to start local solves from.

    ``X`` (m, n) are the round's kept points in score order (``f``, best
    first; every better pool point is among them).  In that order a point is
    chosen unless a better point of ``X``, a solution ``found``, a point
    ``started`` from or a point already chosen lies within the critical
    distance ``r`` (wrapped where ``continuous``), until ``room`` are chosen.
    """
    n = X.shape[1]
    picked = np.empty(max(0, min(room, len(X))), dtype=np.int64)
    count = _pick(
        np.ascontiguousarray(X, dtype=float),
        np.ascontiguousarray(f, dtype=float),
        np.ascontiguousarray(found, dtype=float).reshape(-1, n),
        np.ascontiguousarray(started, dtype=float).reshape(-1, n),
        np.asarray(continuous, dtype=float),
        float(r),
        len(picked),
        picked,
    )
    return picked[:count].tolist()
