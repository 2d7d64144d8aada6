"""Many targets at the fast solver's speed: compiled LM per target, then Drake verification of each.

Any model: the paper's arm or a user's model file (the chain kernel of
``ik._fast``); starts and answers are plant positions, held joints keep their value.

``solve_ik_batch_fast`` is the throughput twin of ``ik._batch.solve_ik_batch``
(same arguments, same ``IkResult`` list, solver ``batch-lm``): every target
runs the Levenberg-Marquardt kernel of ``ik._fast`` from its own start
(``lm_solve_many``: each target stops as soon as it converges), targets not
converged get seeded random restarts, and every answer is then verified by
Drake forward kinematics in one tight loop (``verify_positions``).  A target
that still fails falls back to ``solve_ik_fast`` with its full restart budget.

The time reported per target is the wall time of the solves and the verification divided by
the batch size (result objects and any fallback come on top).
"""

from __future__ import annotations

import time

import numpy as np

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._fast import lm_solve_many, solve_ik_fast
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import random_configurations
from drake_hyperik.units import M_TO_MM


def verify_positions(model: ArmModel, Q: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drake forward kinematics of every row of ``Q``: ``(ee (N, 3), |ee - P| (N,))`` in metres."""
    plant, ctx, frame = model.plant, model.plant_context, model.tip
    set_positions, pose = plant.SetPositions, frame.CalcPoseInWorld
    ee = np.empty((len(Q), 3))
    for i in range(len(Q)):
        set_positions(ctx, Q[i])
        ee[i] = pose(ctx).translation()
    return ee, np.sqrt(np.sum((ee - P) ** 2, axis=1))


def _solve_with_restarts(model, P, Q0, rng, *, tolerance_m, max_iterations, restarts):
    """Batch LM from ``Q0``, then rounds of seeded random starts for the unconverged targets.

    Returns:
        ``(Q, err, iterations, attempts)`` per target; ``err`` is LM's own
        error (m), before the Drake check.
    """
    arm = model.arm
    Q, err, iters = lm_solve_many(model, P, Q0, max_iterations=max_iterations)
    attempts = np.ones(len(P), dtype=int)
    for _ in range(restarts):
        todo = np.flatnonzero(err > tolerance_m)
        if not len(todo):
            break
        q2, err2, it2 = lm_solve_many(
            model, P[todo], random_configurations(arm, rng, len(todo)), max_iterations=max_iterations
        )
        better = err2 < err[todo]
        Q[todo[better]], err[todo[better]] = q2[better], err2[better]
        iters[todo] += it2
        attempts[todo] += 1
    return Q, err, iters, attempts


def solve_ik_batch_fast(
    model: ArmModel,
    targets_m: np.ndarray,
    *,
    seed: int = 0,
    q_starts: np.ndarray | None = None,
    tolerance_m: float = 1e-9,
    max_iterations: int = 100,
    restarts: int = 3,
    fallback: bool = True,
) -> list[IkResult]:
    """Solve IK for many targets; every answer verified by Drake FK.

    Args:
        model: The arm model.
        targets_m: Targets, shape (N, 3), metres.
        seed: Seed of the random starts and restarts (recorded in each result).
        q_starts: Optional first starts, shape (N, nq) plant positions.
        tolerance_m: Success threshold of the Drake-recomputed error.
        max_iterations: LM steps per start.
        restarts: Rounds of fresh seeded random starts for unconverged targets.
        fallback: Give a target that still fails ``solve_ik_fast``'s restarts.

    Returns:
        One ``IkResult`` per target, in order (``solver`` ``batch-lm``, or
        ``lm`` where the fallback answered).
    """
    t0 = time.perf_counter()
    arm = model.arm
    P = np.ascontiguousarray(targets_m, dtype=float).reshape(-1, 3)
    N = len(P)
    rng = np.random.default_rng(seed)
    Q0 = random_configurations(arm, rng, N) if q_starts is None else np.clip(q_starts, arm.q_lower, arm.q_upper)
    Q, err, iters, attempts = _solve_with_restarts(
        model, P, Q0, rng, tolerance_m=tolerance_m, max_iterations=max_iterations, restarts=restarts
    )
    ee, drake_err = verify_positions(model, Q, P)
    share = (time.perf_counter() - t0) / max(N, 1)
    results = []
    # Plain floats and ints once, not per target (this loop is a third of the batch's cost).
    errs, raw, its, atts = drake_err.tolist(), err.tolist(), iters.tolist(), attempts.tolist()
    for i in range(N):
        if errs[i] <= tolerance_m:
            results.append(
                IkResult(
                    target_m=P[i],
                    q=Q[i],
                    success=True,
                    error_m=errs[i],
                    tip_m=ee[i],
                    solver="batch-lm",
                    iterations=its[i],
                    attempts=atts[i],
                    solve_time_s=share,
                    seed=seed,
                    error_before_polish_m=raw[i],
                    checks={"time_is_batch_share": True, "batch_size": N},
                )
            )
        elif fallback:
            r = solve_ik_fast(
                model, P[i], seed=seed + i, q_seed=Q[i], tolerance_m=tolerance_m, max_iterations=max_iterations
            )
            r.solve_time_s += share
            r.attempts += atts[i]
            results.append(r)
        else:
            results.append(
                IkResult(
                    target_m=P[i],
                    q=Q[i],
                    success=False,
                    error_m=errs[i],
                    tip_m=ee[i],
                    solver="batch-lm",
                    iterations=its[i],
                    attempts=atts[i],
                    solve_time_s=share,
                    seed=seed,
                    status="not_solved",
                    error_before_polish_m=raw[i],
                    reason=f"batch LM did not converge (error {errs[i] * M_TO_MM:.3g} mm)",
                    checks={"time_is_batch_share": True, "batch_size": N},
                )
            )
    return results
