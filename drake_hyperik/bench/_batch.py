"""The batch throughput figure (W1b) of ``bench ik`` and ``bench scale``: microseconds per verified target.

:func:`measure_batch` times ``ik._batch_fast.solve_batch`` (LM on every target,
warm started along a space-filling order, seeded restarts, Drake FK
verification of every answer, arrays out) over whole passes on the same
targets and starts: per target = the pass's wall time / targets (and its
CPU time, every thread, beside it: the machine is shared; with a worker also
the calling thread's own CPU time, which bounds the wall on a free core).  Beside it, what
its parts cost alone, each the least wall time of 3 passes per target: the LM
solves of the first pass as ``solve_batch`` makes them (warm started;
``ik._chain_batch.solve_chained``) and, for comparison, from each target's own
start (``lm_solve_many``); and verification, one Drake forward kinematics per
answer on the model's own plant, as ``solve_batch`` does it (``tool_points``:
many answers in one pydrake call, ``ik._fk_many``) and, for comparison, by
two pydrake calls per answer (``SetPositions`` and ``CalcPointsPositions``).
The one-call evaluator is built before the clock (once per model, like the
model; its build time is printed).
Every claimed success is recomputed again from the returned joints by Drake
FK on the model's own context (``position_error_m``), which is what the
bench's check reports.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drake_hyperik.bench._targets import Check
from drake_hyperik.ik._batch_fast import (
    BATCH_ITERATIONS,
    CHAIN_SEGMENT,
    BatchSolution,
    drake_fk_floor_s,
    solve_batch,
)
from drake_hyperik.ik._batch_order import space_filling_order
from drake_hyperik.ik._chain_batch import solve_chained
from drake_hyperik.ik._fast import lm_solve_many
from drake_hyperik.ik._fk_many import tip_fk, two_call_tips

BATCH_TARGET_S = 5e-6
"""Issue 16's target: the batch at or below 5 us per target, every answer verified."""


@dataclasses.dataclass
class BatchFigures:
    """One model's batch figures, for one configuration.

    Attributes:
        label: The model and configuration, as printed.
        threads: Threads the configuration runs (1: this one; 2: an LM worker and this one verifying).
        per_target_s: Median over the passes of wall time / targets (s).
        best_s: The fastest pass's wall time / targets (s).
        cpu_s: Median over the passes of this process's CPU time / targets (s; every thread).
        own_cpu_s: Median over the passes of this (the calling, verifying) thread's CPU time / targets (s):
            with a worker, what bounds the wall time on a free core; steadier than the wall on a shared machine.
        floor_s: Drake FK alone as ``solve_batch`` verifies (one pydrake call per run), least wall time per answer (s).
        kernel_s: The first pass's LM solves alone as ``solve_batch`` makes them (warm started), least wall time per target (s).
        solution: The last pass's answers.
        recomputed_m: Each answer's error recomputed by Drake FK on the model's context (m).
        own_floor_s: Drake FK alone by two pydrake calls per answer (``SetPositions``, ``CalcPointsPositions``) (s).
        cold_kernel_s: The LM solves from each target's own start (no warm starts), per target (s).
        one_call: The answers are verified in one pydrake call per run (``ik._fk_many``; else two per answer).
        build_s: Wall time of building and checking that evaluator (s; once per model, before the clock).
    """

    label: str
    threads: int
    per_target_s: float
    best_s: float
    cpu_s: float
    floor_s: float
    kernel_s: float
    solution: BatchSolution
    recomputed_m: np.ndarray
    own_floor_s: float = float("nan")
    cold_kernel_s: float = float("nan")
    one_call: bool = False
    build_s: float = 0.0
    own_cpu_s: float = float("nan")

    @property
    def claimed_bad(self) -> int:
        """Claimed successes whose recomputed error exceeds the tolerance."""
        return int(np.sum(self.solution.success & (self.recomputed_m > self.solution.tolerance_m)))

    def line(self) -> str:
        n = len(self.recomputed_m)
        fk = f"Drake FK {self.floor_s * 1e6:.2f}" + (
            f" in one call per run ({self.own_floor_s * 1e6:.2f} by two calls per answer)" if self.one_call else ""
        )
        return (
            f"  {self.label:<36} {int(self.solution.success.sum()):>5}/{n:<5} {self.per_target_s * 1e6:8.2f} us/target"
            f"  ({self.threads} thread{'s' if self.threads > 1 else ''}; best pass {self.best_s * 1e6:.2f}, "
            f"cpu {self.cpu_s * 1e6:.2f}"
            + (f", this thread {self.own_cpu_s * 1e6:.2f}" if self.threads > 1 else "")
            + f"; alone: LM {self.kernel_s * 1e6:.2f} warm-started "
            f"({self.cold_kernel_s * 1e6:.2f} from own starts), {fk} us per answer); "
            f"max err {np.max(self.recomputed_m) * 1e3:.2e} mm"
            + (f"; the one-call evaluator built once in {self.build_s:.3f} s" if self.one_call else "")
        )


ALONE_REPEATS = 7
"""Runs of each part alone (LM, Drake FK) whose least time is printed: a few ms each, and the least of 7 steadier on a shared machine."""


def _least_per_target(run, n: int, repeats: int = ALONE_REPEATS) -> float:
    """Least wall time (s) of ``run()`` over ``repeats`` calls, divided by ``n``."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t0)
    return best / max(n, 1)


def measure_batch(
    label: str, model, P: np.ndarray, starts: np.ndarray, *, seed: int, passes: int = 5, tolerance_m: float = 1e-9
) -> list[BatchFigures]:
    """``solve_batch`` on targets ``P`` from ``starts``, ``passes`` times after a warm-up, with its parts alone.

    Two configurations, passes interleaved so that both see the same load:
    the default (1 thread: solve every target, then verify) and one worker
    thread solving while this thread verifies (``workers=1``, 2 threads;
    faster only when a core is free).  Returns one ``BatchFigures`` per configuration.
    """
    configs = (("", 0), (", 1 worker", 1))
    t0 = time.perf_counter()
    fk = tip_fk(model)  # the one-call evaluator, built once per model
    build_s = time.perf_counter() - t0
    solve_batch(model, P[:4], seed=seed, q_starts=starts[:4], tolerance_m=tolerance_m, workers=1)  # numba loads
    walls: dict[int, list[float]] = {w: [] for _, w in configs}
    cpu: dict[int, list[float]] = {w: [] for _, w in configs}
    own: dict[int, list[float]] = {w: [] for _, w in configs}
    solutions: dict[int, BatchSolution] = {}
    for _ in range(passes):
        for _, w in configs:
            t0, c0, h0 = time.perf_counter(), time.process_time(), time.thread_time()
            solutions[w] = solve_batch(model, P, seed=seed, q_starts=starts, tolerance_m=tolerance_m, workers=w)
            walls[w].append((time.perf_counter() - t0) / len(P))
            cpu[w].append((time.process_time() - c0) / len(P))
            own[w].append((time.thread_time() - h0) / len(P))
    floor = drake_fk_floor_s(model, solutions[0].q, repeats=ALONE_REPEATS)
    ctx = model.plant.CreateDefaultContext()
    own_floor = (
        _least_per_target(lambda: two_call_tips(model, solutions[0].q, ctx), len(P)) if fk is not None else floor
    )
    order = space_filling_order(P)
    Po, So = P[order], np.asarray(starts, dtype=float)[order]
    kernel = _least_per_target(
        lambda: solve_chained(model, Po, So, max_iterations=BATCH_ITERATIONS, converge_m=1e-13, segment=CHAIN_SEGMENT),
        len(P),
    )
    cold = _least_per_target(lambda: lm_solve_many(model, P, starts, max_iterations=BATCH_ITERATIONS), len(P))
    out = []
    for name, w in configs:
        recomputed = np.array([model.position_error_m(q, p) for q, p in zip(solutions[w].q, P)])
        out.append(
            BatchFigures(
                label + name,
                1 + w,
                float(np.median(walls[w])),
                float(np.min(walls[w])),
                float(np.median(cpu[w])),
                floor,
                kernel,
                solutions[w],
                recomputed,
                own_floor_s=own_floor,
                cold_kernel_s=cold,
                one_call=fk is not None,
                build_s=build_s,
                own_cpu_s=float(np.median(own[w])),
            )
        )
    return out


def batch_check(figures: BatchFigures) -> Check:
    """The check of one configuration: every claimed success within tolerance by Drake FK on the model's context."""
    n = int(figures.solution.success.sum())
    return Check(
        f"batch LM {figures.label}: claimed successes, by Drake FK on the model's context",
        figures.claimed_bad == 0,
        f"{n - figures.claimed_bad}/{n} within 1e-6 mm",
    )


def best_of(figures: list[BatchFigures]) -> BatchFigures:
    """The configuration with the least median time per target."""
    return min(figures, key=lambda f: f.per_target_s)
