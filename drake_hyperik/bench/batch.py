"""The batch throughput figure (W1b) of ``bench ik`` and ``bench scale``: microseconds per verified target.

:func:`measure_batch` times ``ik.batch_fast.solve_batch`` (LM on every target,
seeded restarts, Drake FK verification of every answer, arrays out) over whole
passes on the same targets and starts, and beside it the floor that
verification alone costs: one Drake forward kinematics call per target
(``verify_positions``: ``SetPositions`` and ``CalcPointsPositions`` on one
reused plant context).  Every claimed success is recomputed again from the
returned joints by Drake FK on the model's own context (``position_error_m``),
which is what the bench's check reports.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drake_hyperik.ik.batch_fast import BatchSolution, drake_fk_floor_s, solve_batch

__all__ = ["BATCH_TARGET_S", "BatchFigures", "measure_batch"]

BATCH_TARGET_S = 5e-6
"""Issue 16's target: the batch at or below 5 us per target, every answer verified."""


@dataclasses.dataclass
class BatchFigures:
    """One model's batch figures.

    Attributes:
        label: The model, as printed.
        per_target_s: Median over the passes of wall time / targets (s).
        best_s: The fastest pass's wall time / targets (s).
        floor_s: Drake FK alone, least wall time per call (s).
        solution: The last pass's answers.
        recomputed_m: Each answer's error recomputed by Drake FK on the model's context (m).
    """

    label: str
    per_target_s: float
    best_s: float
    floor_s: float
    solution: BatchSolution
    recomputed_m: np.ndarray

    @property
    def claimed_bad(self) -> int:
        """Claimed successes whose recomputed error exceeds the tolerance."""
        return int(np.sum(self.solution.success & (self.recomputed_m > self.solution.tolerance_m)))

    def line(self) -> str:
        n = len(self.recomputed_m)
        return (f"  {self.label:<26} {int(self.solution.success.sum()):>5}/{n:<5} {self.per_target_s * 1e6:8.2f} us/target"
                f"  (best pass {self.best_s * 1e6:.2f}; Drake FK alone {self.floor_s * 1e6:.2f} us per call, "
                f"{100 * self.floor_s / self.per_target_s:.0f} % of it); max err {np.max(self.recomputed_m) * 1e3:.2e} mm")


def measure_batch(label: str, model, P: np.ndarray, starts: np.ndarray, *, seed: int, passes: int = 5,
                  tolerance_m: float = 1e-9) -> BatchFigures:
    """``solve_batch`` on targets ``P`` from ``starts``, ``passes`` times after a warm-up, with the FK floor."""
    solve_batch(model, P[:4], seed=seed, q_starts=starts[:4], tolerance_m=tolerance_m)  # numba loads once
    walls, solution = [], None
    for _ in range(passes):
        t0 = time.perf_counter()
        solution = solve_batch(model, P, seed=seed, q_starts=starts, tolerance_m=tolerance_m)
        walls.append((time.perf_counter() - t0) / len(P))
    assert solution is not None  # passes >= 1
    recomputed = np.array([model.position_error_m(q, p) for q, p in zip(solution.q, P)])
    return BatchFigures(label, float(np.median(walls)), float(np.min(walls)), drake_fk_floor_s(model, solution.q),
                        solution, recomputed)
