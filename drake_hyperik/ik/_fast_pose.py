"""Fast 6-D pose IK of any serial arm: Levenberg-Marquardt on the chain kernel, verified by Drake FK.

``solve_pose_ik_fast`` is the latency twin of ``ik._pose.solve_pose_ik``: the
same ``PoseTarget`` and the same verified ``PoseResult`` (solver ``lm``), but
no ``MathematicalProgram``.  The local solve is the chain kernel
(``ik._chain_kernel``) on 6 residuals, the position error and the orientation
error log(R_WT R_WE^T) weighted by ``orientation_weight_m`` (m/rad), with the
joint limits kept inside every step; it restarts from seeded random starts
(a count, never a time).  The answer's position error and orientation angle
are then recomputed from the returned joints by Drake forward kinematics;
only those decide ``success``.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hyperik.errors import InputError
from drake_hyperik.ik._fast import SOLVER, FastSolver, fast_solver
from drake_hyperik.ik._pose_target import PoseResult, PoseTarget, orientation_error_rad
from drake_hyperik.units import M_TO_MM, rad_to_deg


def pose_target_vector(target: PoseTarget) -> np.ndarray:
    """The kernel's pose target (12,): P (m), then R_WT row-major."""
    return np.concatenate([target.p_W_m, target.R_WT.matrix().reshape(9)])


def solve_pose_ik_fast(
    model,
    target: PoseTarget,
    *,
    seed: int = 0,
    q_seed: np.ndarray | None = None,
    tolerance_m: float = 1e-9,
    converge_m: float = 1e-13,
    converge_rad: float = 1e-12,
    max_iterations: int = 100,
    max_restarts: int = 20,
    orientation_weight_m: float | None = None,
) -> PoseResult:
    """Pose IK of one target by Levenberg-Marquardt on the chain Jacobian, verified by Drake FK.

    Args:
        model: The arm model (``build_model`` or ``build_model_from_file``;
            its joint limits are respected, its held joints keep their value).
        target: The pose (its ``orientation_tolerance_rad`` is the orientation bar).
        seed: Seed of the random restarts (and of the first start when
            ``q_seed`` is None); recorded in the result.
        q_seed: First start, plant positions (clamped to the limits).
        tolerance_m: Success threshold of the Drake-recomputed position error.
        converge_m, converge_rad: Kernel errors at which a local solve stops.
        max_iterations: Steps per local solve.
        max_restarts: Random restarts after the first start (a count).
        orientation_weight_m: Weight w (m/rad) of the orientation residual;
            default the chain's length / pi (``FastSolver.orientation_weight_m``).

    Returns:
        A ``PoseResult`` (solver ``lm``): ``success`` only when the position
        and the orientation errors recomputed by Drake FK from the returned
        joints are within ``tolerance_m`` and the target's tolerance; else
        status ``unreachable`` (the position beyond reach) or ``not_solved``.

    Raises:
        InputError: ``q_seed`` not one finite value per plant position, or a
            weight not finite and > 0.
    """
    t0 = time.perf_counter()
    if not isinstance(target, PoseTarget):
        raise InputError("target", target, "must be a PoseTarget")
    if orientation_weight_m is not None and not (math.isfinite(orientation_weight_m) and orientation_weight_m > 0):
        raise InputError("orientation_weight_m", orientation_weight_m, "must be finite and > 0")
    solver = fast_solver(model)
    goal = pose_target_vector(target)
    outside = solver.outside_m(*target.p_W_m.tolist())
    rng, start = solver.first_start(seed, q_seed)
    budget = 1 + (min(max_restarts, 2) if outside > 0 else max_restarts)
    best_q, best_raw, steps, attempts = _pose_restarts(
        solver,
        goal,
        start,
        rng,
        seed=seed,
        q_seed=q_seed,
        budget=budget,
        tolerance_m=tolerance_m,
        tolerance_rad=target.orientation_tolerance_rad,
        converge_m=converge_m,
        converge_rad=converge_rad,
        max_iterations=max_iterations,
        weight=orientation_weight_m,
    )
    result = drake_pose_result(
        model,
        target,
        solver.to_plant(best_q),
        tolerance_m=tolerance_m,
        seed=seed,
        steps=steps,
        attempts=attempts,
        raw_m=best_raw,
        t0=t0,
    )
    err, ang = result.error_m, result.orientation_error_rad
    if not result.success:
        if outside > 0:
            result.status = "unreachable"
            result.reason = (
                f"target is {outside * M_TO_MM:.3f} mm beyond the arm's reach bound of "
                f"{solver.reach_m * M_TO_MM:.3f} mm; closest configuration reported"
            )
        else:
            result.status = "not_solved"
            result.reason = (
                f"no verified pose in {attempts} starts ({steps} LM steps); best position "
                f"error {err * M_TO_MM:.3g} mm, orientation error {rad_to_deg(ang):.3g} deg"
            )
    return result


def drake_pose_result(
    model,
    target: PoseTarget,
    q: np.ndarray,
    *,
    tolerance_m: float,
    seed: int,
    steps: int,
    attempts: int,
    raw_m: float,
    t0: float,
) -> PoseResult:
    """The kernel's answer ``q`` (plant positions) as a ``PoseResult`` (solver ``lm``), judged by Drake FK.

    The independent check: the tool pose by Drake forward kinematics from the
    returned joints; ``success`` when its position error is within
    ``tolerance_m`` and its orientation error within the target's tolerance.
    ``raw_m``: the kernel's own position error; ``t0``: the solve's start (``time.perf_counter``).
    """
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    err = float(np.linalg.norm(X.translation() - target.p_W_m))
    ang = orientation_error_rad(X.rotation(), target.R_WT)
    return PoseResult(
        target_m=target.p_W_m,
        q=q,
        success=bool(err <= tolerance_m and ang <= target.orientation_tolerance_rad),
        error_m=err,
        tip_m=X.translation().copy(),
        solver=SOLVER,
        iterations=steps,
        attempts=attempts,
        solve_time_s=time.perf_counter() - t0,
        seed=seed,
        error_before_polish_m=raw_m,
        joint_names=tuple(getattr(model, "joint_names", ())),
        pose=target,
        orientation_error_rad=ang,
        ee_rpy_rad=RollPitchYaw(X.rotation()).vector(),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
    )


def _pose_restarts(
    solver: FastSolver,
    goal,
    start,
    rng,
    *,
    seed,
    q_seed,
    budget,
    tolerance_m,
    tolerance_rad,
    converge_m,
    converge_rad,
    max_iterations,
    weight,
):
    """Local pose solves from ``start`` then seeded random starts.

    Returns:
        ``(best chain q, its kernel position error, steps, attempts)``; best by
        the error in units of the tolerances.
    """
    saved = solver.orientation_weight_m
    if weight is not None:
        solver.orientation_weight_m = float(weight)
    best_q, best_score, best_raw, steps, attempts = None, math.inf, math.inf, 0, 0
    try:
        while attempts < budget:
            attempts += 1
            try:
                q, ep, er, it = solver.local(
                    goal, start, max_iterations=max_iterations, converge_m=converge_m, converge_rad=converge_rad
                )
            except ValueError:  # math.cos(inf) in the plain-Python kernel
                ep = math.nan
            if math.isnan(ep):
                raise InputError("q_seed", q_seed, f"needs {solver.nq} finite joint angles")
            steps += it
            score = ep / tolerance_m + er / tolerance_rad
            if best_q is None or score < best_score:
                best_q, best_score, best_raw = q, score, ep
            if ep <= tolerance_m and er <= tolerance_rad:
                break
            if rng is None:
                rng = solver.generator(seed)
            start = solver.random_start(rng)
    finally:
        solver.orientation_weight_m = saved
    return best_q, best_raw, steps, attempts
