"""Many targets at once: Levenberg-Marquardt on the arm's chain per target, then Drake verification.

For throughput (workspace sweeps, thousands of targets), ``solve_ik_batch``
runs the chain kernel (``ik._fast.lm_solve_many``: damped least squares with
an adaptive damping, joint limits inside the step) on every target in one
compiled loop.  Targets still unsolved after
``max_iterations`` are restarted from new seeded random points.  Every answer
is then verified by Drake forward kinematics like any other; a target that
fails verification falls back to ``solve_ik`` (SNOPT with restarts), so the
batch is never less reliable than the single-target path.

The time reported per target is the batch's wall time divided by its size.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._fast import lm_solve_many
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import random_configurations, solve_ik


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
    t0 = time.perf_counter()
    arm = model.arm
    P = np.asarray(targets_m, dtype=float).reshape(-1, 3)
    N = len(P)
    rng = np.random.default_rng(seed)
    q = random_configurations(arm, rng, N) if q_starts is None else np.array(q_starts, dtype=float)
    q, err, iters = lm_solve_many(arm, P, q, max_iterations=options.max_iterations, converge_m=options.converge_m)
    for _ in range(options.restarts):
        todo = np.flatnonzero(err > options.tolerance_m)
        if not len(todo):
            break
        q2, err2, it2 = lm_solve_many(
            arm,
            P[todo],
            random_configurations(arm, rng, len(todo)),
            max_iterations=options.max_iterations,
            converge_m=options.converge_m,
        )
        q[todo], err[todo], iters[todo] = q2, err2, iters[todo] + it2
    share = (time.perf_counter() - t0) / max(N, 1)
    results = []
    fallback_program = None
    for i in range(N):
        ee = model.tip_position(q[i])
        e = float(np.linalg.norm(ee - P[i]))
        if e <= options.tolerance_m:
            results.append(
                IkResult(
                    target_m=P[i],
                    q=q[i],
                    success=True,
                    error_m=e,
                    tip_m=ee,
                    solver="batch-lm",
                    iterations=int(iters[i]),
                    attempts=1,
                    solve_time_s=share,
                    seed=seed,
                    checks={"time_is_batch_share": True, "batch_size": N},
                )
            )
            continue
        if options.fallback:
            if fallback_program is None:
                fallback_program = build_ik(model, IkOptions())
            r = solve_ik(model, P[i], program=fallback_program, seed=seed + i)
            r.solve_time_s += share
            results.append(r)
        else:
            results.append(
                IkResult(
                    target_m=P[i],
                    q=q[i],
                    success=False,
                    error_m=e,
                    tip_m=ee,
                    solver="batch-lm",
                    iterations=int(iters[i]),
                    attempts=1 + options.restarts,
                    solve_time_s=share,
                    seed=seed,
                    status="not_solved",
                    reason=f"batch LM did not converge (error {e * 1000:.3g} mm)",
                )
            )
    return results
