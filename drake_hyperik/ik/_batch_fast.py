"""Many targets at the fast solver's speed: compiled LM per target, then Drake verification of each.

Any model: the paper's arm or a user's model file (the chain kernel of
``ik._fast``); starts and answers are plant positions, held joints keep their value.

:func:`solve_batch` is the throughput path and returns arrays
(:class:`BatchSolution`): the targets are taken in a space-filling order and
every target runs the Levenberg-Marquardt kernel in one compiled call, warm
started from the answer of its predecessor in that order (within segments of
``CHAIN_SEGMENT``; its own start when that does not converge:
``ik._chain_batch.solve_chained``), and every answer is then verified by
Drake forward kinematics on the model's own plant (``tool_points``: a run
of answers in one pydrake call, ``ik._fk_many``); with ``workers`` the kernel runs in worker threads
(``ik._chain_batch.BackgroundSolve``, answers written in place) while this thread verifies the
answers already done.  A target whose kernel error is still above the
tolerance gets its seeded random restarts in the same compiled call
(``ik._batch_kernel``: in the worker thread, beside the verification), and
is verified once, its best answer.  ``success`` means the Drake-recomputed
error is within ``tolerance_m`` and the joints within their limits (the
acceptance's ``LIMIT_SLACK_RAD``).  The answers do not depend on the threads:
the segments are fixed by the targets alone.

``solve_ik_batch_fast`` is its list form (one ``IkResult`` per target, solver
``batch-lm``): a target that still fails falls back to ``solve_ik_fast`` with
its full restart budget.

The time reported per target is the wall time of the solves and the
verification divided by the batch size.
"""

from __future__ import annotations

import dataclasses
import time
import weakref

import numpy as np

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._batch_order import in_target_order, space_filling_order
from drake_hyperik.ik._chain_batch import BackgroundSolve, chained_rows
from drake_hyperik.ik._checks import LIMIT_SLACK_RAD
from drake_hyperik.ik._fast import solve_ik_fast
from drake_hyperik.ik._fk_many import tip_fk, two_call_tips
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._starts import random_configurations
from drake_hyperik.units import M_TO_MM

BATCH_ITERATIONS = 30
"""LM steps per start of the batch: a start stalled longer is cheaper to restart than to push on."""

CHAIN_SEGMENT = 32
"""Targets per warm-start segment of the batch (``solve_batch``'s ``segment``)."""

_CONTEXTS: "weakref.WeakKeyDictionary[object, object]" = weakref.WeakKeyDictionary()


def _fk_context(model):
    """A plant context of ``model`` kept for verification (a bare plant context: cheaper to update)."""
    ctx = _CONTEXTS.get(model)
    if ctx is None:
        ctx = _CONTEXTS[model] = model.plant.CreateDefaultContext()
    return ctx


def tool_points(model: ArmModel, Q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Drake forward kinematics of the tool point (N, 3) of every row of plant positions ``Q`` (N, nq).

    In one pydrake call (``ik._fk_many``), or, for a model without it, by
    ``SetPositions`` and ``CalcPointsPositions`` per row on one context of
    the model's own plant.  ``out`` (3, N): filled, and its transpose returned.
    """
    fk = tip_fk(model)
    if fk is not None:
        return fk.tip_positions(Q, out=out)
    ee = two_call_tips(model, Q, _fk_context(model))
    if out is None:
        return ee
    out[:] = ee.T
    return out.T


def verify_positions(model: ArmModel, Q: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Drake forward kinematics of every row of ``Q``: ``(ee (N, 3), |ee - P| (N,))`` in metres (``tool_points``)."""
    ee = tool_points(model, Q)
    return ee, np.sqrt(np.sum((ee - P) ** 2, axis=1))


def drake_fk_floor_s(model: ArmModel, Q: np.ndarray, *, repeats: int = 3) -> float:
    """Least wall time (s) per configuration of ``tool_points`` over ``repeats`` passes: the Drake FK floor."""
    Q = np.asarray(Q, dtype=float)
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        tool_points(model, Q)
        best = min(best, time.perf_counter() - t0)
    return best / max(len(Q), 1)


@dataclasses.dataclass
class BatchSolution:
    """Every target's answer as arrays, in target order (SI units).

    Attributes:
        targets_m: The targets (N, 3).
        q: Answers (N, nq), plant positions.
        success: Verified: Drake-FK error within ``tolerance_m``, joints within the limits (N,).
        error_m: ||E(q) - P|| by Drake forward kinematics (N,).
        tip_m: E(q) by Drake forward kinematics (N, 3).
        error_before_polish_m: The kernel's own error (N,).
        iterations: LM steps over every start (N,).
        attempts: Starts used (N,).
        seed: Seed of the random starts and restarts.
        tolerance_m: The success threshold.
        wall_s: Wall time of the whole batch (solves, restarts, verification).
    """

    targets_m: np.ndarray
    q: np.ndarray
    success: np.ndarray
    error_m: np.ndarray
    tip_m: np.ndarray
    error_before_polish_m: np.ndarray
    iterations: np.ndarray
    attempts: np.ndarray
    seed: int
    tolerance_m: float
    wall_s: float

    def results(self) -> list[IkResult]:
        """One ``IkResult`` per target (solver ``batch-lm``; time: the batch's share)."""
        n = len(self.q)
        share = self.wall_s / max(n, 1)
        # Plain floats and ints once, not per target (this loop costs more than a Drake FK call per target).
        errs, raw, its, atts = (
            self.error_m.tolist(),
            self.error_before_polish_m.tolist(),
            self.iterations.tolist(),
            self.attempts.tolist(),
        )
        out = []
        for i, ok in enumerate(self.success.tolist()):
            r = IkResult(
                target_m=self.targets_m[i],
                q=self.q[i],
                success=ok,
                error_m=errs[i],
                tip_m=self.tip_m[i],
                solver="batch-lm",
                iterations=its[i],
                attempts=atts[i],
                solve_time_s=share,
                seed=self.seed,
                error_before_polish_m=raw[i],
                checks={"time_is_batch_share": True, "batch_size": n},
            )
            if not ok:
                r.status = "not_solved"
                r.reason = (
                    f"batch LM did not converge (error {errs[i] * M_TO_MM:.3g} mm)"
                    if not errs[i] <= self.tolerance_m
                    else "batch LM answer outside the joint limits"
                )
            out.append(r)
        return out


def solve_batch(
    model: ArmModel,
    targets_m: np.ndarray,
    *,
    seed: int = 0,
    q_starts: np.ndarray | None = None,
    tolerance_m: float = 1e-9,
    converge_m: float = 1e-13,
    max_iterations: int = BATCH_ITERATIONS,
    restarts: int = 5,
    workers: int = 0,
    segment: int = CHAIN_SEGMENT,
) -> BatchSolution:
    """Solve IK for many targets into arrays; every answer verified by Drake FK.

    Args:
        model: The arm model.
        targets_m: Targets, shape (N, 3), metres.
        seed: Seed of the random starts and restarts (recorded).
        q_starts: Optional own starts, shape (N, nq) plant positions.
        tolerance_m: Success threshold of the Drake-recomputed error.
        converge_m: Kernel error at which a target stops iterating.
        max_iterations: LM steps per start (a stalled start is cheaper to restart than to push on).
        restarts: Fresh random starts for a target whose kernel error is still above
            ``tolerance_m``, in the kernel's own call (``ik._batch_kernel``: seeded by ``seed``
            and the target's index, so a target's restarts depend on nothing else).
        workers: Threads solving while this one verifies the answers done (0, the default: solve
            all here, then verify; on a machine with a free core, 1 hides the verification's time).
        segment: Warm starts: the targets are taken in a space-filling order
            (``space_filling_order``) cut into segments of this many; in a
            segment each target starts from the answer of the last converged
            target before it, and from its own start if that does not converge
            (the first of a segment from its own start).  1: every target from
            its own start only.
    """
    t0 = time.perf_counter()
    arm = model.arm
    P0 = np.ascontiguousarray(targets_m, dtype=float).reshape(-1, 3)
    N = len(P0)
    # Everything below runs in the space-filling order; the answers are put back in target order at the end.
    order = space_filling_order(P0) if segment > 1 else np.arange(N)
    if q_starts is None:
        S = random_configurations(arm, np.random.default_rng(seed), N)
    else:
        S = np.asarray(q_starts, dtype=float).reshape(N, -1)  # clamped to the limits as each row is taken
    eeT = np.empty((3, N))  # the tool points by Drake FK, as 3 x N (the verification's columns land there)
    # 1. The kernel solves the next targets while this thread verifies those done by Drake FK.
    its, conv = max_iterations, converge_m
    if workers > 0:
        # Runs of at least 32 targets: one verification call each.
        # When no run is ready (at the start, or when the kernel is the slower part), this thread
        # solves the last segment of a worker's block itself (``steal``).  Each thread takes its
        # targets and starts in the space-filling order itself, and the worker writes the answers
        # where they stay: a run is a range of rows, verified in place.
        solve = BackgroundSolve(
            model,
            P0,
            S,
            max_iterations=its,
            converge_m=conv,
            workers=workers,
            segment=segment,
            order=order,
            restarts=restarts,  # each target's restarts, in the kernel's own call
            tolerance_m=tolerance_m,
            seed=seed,
        )
        Q, P, rows = solve.q, solve.P, solve.out
        for s, e in solve.runs(32, steal=True):
            tool_points(model, Q[s:e], out=eeT[:, s:e])
    else:
        P, Q0 = P0[order], S[order]
        np.clip(Q0, arm.q_lower, arm.q_upper, out=Q0)
        Q, rows = chained_rows(
            model,
            P,
            Q0,
            max_iterations=its,
            converge_m=conv,
            segment=segment,
            restarts=restarts,
            tolerance_m=tolerance_m,
            seed=seed,
            ids=order,
        )
        tool_points(model, Q, out=eeT)
    # Back in target order, with each error from its Drake FK tool point and the acceptance's joint-limit
    # rule recomputed from every answer's joints (the kernel clamps to them): one compiled pass.
    q, tip, err, raw, iters, attempts, success = in_target_order(
        order, Q, eeT, P, rows, arm.q_lower, arm.q_upper, LIMIT_SLACK_RAD, tolerance_m
    )
    return BatchSolution(
        targets_m=P0,
        q=q,
        success=success,
        error_m=err,
        tip_m=tip,
        error_before_polish_m=raw,
        iterations=iters,
        attempts=attempts,
        seed=seed,
        tolerance_m=tolerance_m,
        wall_s=time.perf_counter() - t0,
    )


def solve_ik_batch_fast(
    model: ArmModel,
    targets_m: np.ndarray,
    *,
    seed: int = 0,
    q_starts: np.ndarray | None = None,
    tolerance_m: float = 1e-9,
    max_iterations: int = BATCH_ITERATIONS,
    restarts: int = 5,
    fallback: bool = True,
) -> list[IkResult]:
    """Solve IK for many targets; every answer verified by Drake FK (``solve_batch``, one result per target).

    Args:
        model: The arm model.
        targets_m: Targets, shape (N, 3), metres.
        seed: Seed of the random starts and restarts (recorded in each result).
        q_starts: Optional first starts, shape (N, nq) plant positions.
        tolerance_m: Success threshold of the Drake-recomputed error.
        max_iterations: LM steps per start.
        restarts: Fresh seeded random starts per target whose kernel error stays above ``tolerance_m``.
        fallback: Give a target that still fails ``solve_ik_fast``'s restarts.

    Returns:
        One ``IkResult`` per target, in order (``solver`` ``batch-lm``, or
        ``lm`` where the fallback answered).
    """
    batch = solve_batch(
        model,
        targets_m,
        seed=seed,
        q_starts=q_starts,
        tolerance_m=tolerance_m,
        max_iterations=max_iterations,
        restarts=restarts,
    )
    results = batch.results()
    if fallback:
        for i in np.flatnonzero(~batch.success).tolist():
            r = solve_ik_fast(model, batch.targets_m[i], seed=seed + i, q_seed=batch.q[i], tolerance_m=tolerance_m)
            r.solve_time_s += results[i].solve_time_s
            r.attempts += results[i].attempts
            results[i] = r
    return results
