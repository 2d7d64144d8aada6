"""Many targets at once: Levenberg-Marquardt on the arm's chain per target, then Drake verification.

For throughput (workspace sweeps, thousands of targets), ``solve_ik_batch``
runs ``ik._batch_fast.solve_batch``: the chain kernel (damped least squares with
an adaptive damping, joint limits inside the step) on every target in one
compiled call, then verifies every answer by Drake forward kinematics
(``solve_batch(workers=...)`` runs the kernel in worker threads while the
calling thread verifies); targets that do not verify are
restarted from new seeded random points.  A target that still fails falls
back to ``solve_ik`` (SNOPT with restarts), so the batch is never less
reliable than the single-target path.

The time reported per target is the batch's wall time divided by its size.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._batch_fast import solve_batch
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import solve_ik


@dataclasses.dataclass
class BatchOptions:
    """Settings of the batched solver.

    Attributes:
        tolerance_m: Success threshold of the position error (1e-9 m = 1e-6 mm).
        converge_m: Error at which a target stops iterating (polished far below
            ``tolerance_m``, to the paper's precision).
        max_iterations: Iterations per restart round.
        restarts: Rounds of fresh random starts for targets not yet converged.
        fallback: Solve targets that fail verification with ``solve_ik`` (SNOPT).
    """

    tolerance_m: float = 1e-9
    converge_m: float = 1e-15
    max_iterations: int = 40
    restarts: int = 3
    fallback: bool = True


def solve_ik_batch(
    model: ArmModel,
    targets_m: np.ndarray,
    *,
    seed: int = 0,
    options: BatchOptions | None = None,
    q_starts: np.ndarray | None = None,
) -> list[IkResult]:
    """Solve IK for many targets at once; every answer verified by Drake FK.

    Args:
        model: The arm model.
        targets_m: Targets, shape (N, 3), metres.
        seed: Seed of the random starts (recorded in each result).
        options: Settings.
        q_starts: Optional first starts, shape (N, n).

    Returns:
        One ``IkResult`` per target, in order (``solver`` is ``batch-lm``, or
        ``snopt`` where the fallback solved it).
    """
    options = options or BatchOptions()
    batch = solve_batch(
        model,
        targets_m,
        seed=seed,
        q_starts=q_starts,
        tolerance_m=options.tolerance_m,
        converge_m=options.converge_m,
        max_iterations=options.max_iterations,
        restarts=options.restarts,
    )
    results = batch.results()
    if options.fallback:
        fallback_program = None
        for i in np.flatnonzero(~batch.success).tolist():
            if fallback_program is None:
                fallback_program = build_ik(model, IkOptions())
            r = solve_ik(model, batch.targets_m[i], program=fallback_program, seed=seed + i)
            r.solve_time_s += results[i].solve_time_s
            results[i] = r
    return results
