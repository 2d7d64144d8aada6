"""The batch throughput figure (W1b) of ``bench ik`` and ``bench scale``: microseconds per verified target.

:func:`measure_batch` times ``ik._batch_fast.solve_batch`` (LM on every target,
seeded restarts, Drake FK verification of every answer, arrays out) over whole
passes on the same targets and starts, and beside it what its two parts cost alone: the LM solves of
the first pass (``lm_solve_many``) and verification, one Drake forward
kinematics call per target (``verify_positions``: ``SetPositions`` and
``CalcPointsPositions`` on one reused plant context).  Every claimed success is recomputed again from the
returned joints by Drake FK on the model's own context (``position_error_m``),
which is what the bench's check reports.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drake_hyperik.bench._targets import Check
from drake_hyperik.ik._batch_fast import BATCH_ITERATIONS, BatchSolution, drake_fk_floor_s, solve_batch
from drake_hyperik.ik._fast import lm_solve_many

BATCH_TARGET_S = 5e-6
"""Issue 16's target: the batch at or below 5 us per target, every answer verified."""


@dataclasses.dataclass
class BatchFigures:
    """One model's batch figures.

    Attributes:
        label: The model, as printed.
        per_target_s: Median over the passes of wall time / targets (s).
        best_s: The fastest pass's wall time / targets (s).
        cpu_s: Median over the passes of this process's CPU time / targets (s; every thread).
        floor_s: Drake FK alone, least wall time per call (s).
        kernel_s: The first pass's LM solves alone (no restarts, no verification), least wall time per target (s).
        solution: The last pass's answers.
        recomputed_m: Each answer's error recomputed by Drake FK on the model's context (m).
    """

    label: str
    per_target_s: float
    best_s: float
    cpu_s: float
    floor_s: float
    kernel_s: float
    solution: BatchSolution
    recomputed_m: np.ndarray

    @property
    def claimed_bad(self) -> int:
        """Claimed successes whose recomputed error exceeds the tolerance."""
        return int(np.sum(self.solution.success & (self.recomputed_m > self.solution.tolerance_m)))

    def line(self) -> str:
        n = len(self.recomputed_m)
        return (
            f"  {self.label:<36} {int(self.solution.success.sum()):>5}/{n:<5} {self.per_target_s * 1e6:8.2f} us/target"
            f"  (best pass {self.best_s * 1e6:.2f}, cpu {self.cpu_s * 1e6:.2f}; alone: LM {self.kernel_s * 1e6:.2f}, Drake FK "
            f"{self.floor_s * 1e6:.2f} us per call); max err {np.max(self.recomputed_m) * 1e3:.2e} mm"
        )


def measure_batch(
    label: str, model, P: np.ndarray, starts: np.ndarray, *, seed: int, passes: int = 5, tolerance_m: float = 1e-9
) -> list[BatchFigures]:
    """``solve_batch`` on targets ``P`` from ``starts``, ``passes`` times after a warm-up, with the FK floor.

    Two configurations, passes interleaved so that both see the same load:
    the default (solve every target, then verify) and one worker thread
    solving while this thread verifies (``workers=1``; faster only when a
    core is free).  Returns one ``BatchFigures`` per configuration.
    """
    configs = (("", 0), (", 1 worker", 1))
    solve_batch(model, P[:4], seed=seed, q_starts=starts[:4], tolerance_m=tolerance_m, workers=1)  # numba loads
    walls: dict[int, list[float]] = {w: [] for _, w in configs}
    cpu: dict[int, list[float]] = {w: [] for _, w in configs}
    solutions: dict[int, BatchSolution] = {}
    for _ in range(passes):
        for _, w in configs:
            t0, c0 = time.perf_counter(), time.process_time()
            solutions[w] = solve_batch(model, P, seed=seed, q_starts=starts, tolerance_m=tolerance_m, workers=w)
            walls[w].append((time.perf_counter() - t0) / len(P))
            cpu[w].append((time.process_time() - c0) / len(P))
    floor = drake_fk_floor_s(model, solutions[0].q)
    kernel = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        lm_solve_many(model, P, starts, max_iterations=BATCH_ITERATIONS)
        kernel = min(kernel, (time.perf_counter() - t0) / len(P))
    out = []
    for name, w in configs:
        recomputed = np.array([model.position_error_m(q, p) for q, p in zip(solutions[w].q, P)])
        out.append(
            BatchFigures(
                label + name,
                float(np.median(walls[w])),
                float(np.min(walls[w])),
                float(np.median(cpu[w])),
                floor,
                kernel,
                solutions[w],
                recomputed,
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
