"""6-D poses among obstacles: the chain kernel's pose LM first, then the constraint formulation's program.

:func:`solve_pose` solves one pose target of a
:class:`~drake_hyperik.ik._clutter.ClutterProblem` (constraint formulation).
As for a position among obstacles (``ik._clutter_lm``), most poses have
collision-free answers, and the program with the minimum-distance constraint
(SNOPT or IPOPT, ~15-30 ms) is more than is needed: in first mode without an
approach constraint (``ClutterProblem._lm_first``), the chain kernel's pose
Levenberg-Marquardt (``FastSolver.local`` on 6 residuals, the joint limits
inside every step) runs first, from the caller's start or a seeded random one,
then seeded random ones, ``POSE_LM_STARTS`` at most (a count, never a time).
An answer on the pose (the kernel's errors within the tolerances) with no link
point in a bounding box (Eq. 6's m = 0) goes at once to the one acceptance
(``ik._acceptance.accept``: position and orientation by Drake FK, the joint
limits, exact SceneGraph distances >= the clearance asked) and to the
formulation's own constraint (``ClutterProblem.constraint_holds``); the
others wait, fewest box points first, for a second round after the last start;
``POSE_EXACT_CHECKS`` exact checks at most.  The first answer that passes is
the result (solver ``lm``, ``stage`` ``lm``); when none does, the program
solves the pose as before, and its answer goes through the same acceptance.
"""

from __future__ import annotations

import time

import numpy as np

from drake_hyperik.errors import Unsupported
from drake_hyperik.ik._acceptance import Task, accept, clearance_shortfall
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.ik._fast_pose import drake_pose_result, pose_target_vector
from drake_hyperik.ik._pose import build_pose_ik, solve_pose_ik
from drake_hyperik.ik._pose_target import PoseResult, PoseTarget
from drake_hyperik.ik._program import IkOptions
from drake_hyperik.units import M_TO_MM

POSE_LM_STARTS = 32
"""Pose LM starts (the first from the caller's start when given) before the program takes over."""

POSE_EXACT_CHECKS = 8
"""Most kernel answers checked by exact distances before the program takes over (~0.2-0.5 ms each)."""

POSE_LM_ITERATIONS = 100
"""LM steps per start (as ``solve_pose_ik_fast``)."""


def solve_pose(
    problem, target: PoseTarget, *, seed: int = 0, q_seed: np.ndarray | None = None, lm_stage: bool = True
) -> PoseResult:
    """One pose among the obstacles of ``problem``: the kernel first (first mode), then the program; verified.

    ``lm_stage`` False: the program alone (what ``hyperik bench clutter`` compares the stage with).

    Raises:
        Unsupported: the problem uses the penalty method (Eq. 6 has no orientation term).
    """
    o = problem.options
    if o.formulation != "constraint":
        raise Unsupported(
            "solver.name",
            "nelder-mead",
            "cannot solve poses among obstacles: the paper's "
            "penalty method (Eq. 6) has no orientation term; use snopt or ipopt",
        )
    t0 = time.perf_counter()
    p = np.asarray(target.p_W_m, dtype=float)
    reason = problem.scene.infeasibility(problem.arm, p, clearance_m=o.clearance_m)
    task = problem.task(p, R_WT=target.R_WT.matrix(), orientation_tolerance_rad=target.orientation_tolerance_rad)
    found = (
        None
        if reason or not (lm_stage and problem._lm_first)
        else _pose_lm_stage(problem, target, task, seed, q_seed, t0)
    )
    if found is not None:
        result, ok, figures = found
    else:
        prog = build_pose_ik(problem.model, target, problem.ik_options, max_solver_iterations=o.max_solver_iterations)
        if problem.distance_binding is not None:
            prog.ik.AddMinimumDistanceLowerBoundConstraint(o.clearance_m, o.influence_m)
        options = (
            problem.ik_options if not reason else IkOptions(solver=o.solver, max_attempts=1, tolerance_m=o.tolerance_m)
        )
        result = solve_pose_ik(
            problem.model,
            target,
            options=options,
            seed=seed,
            program=prog,
            accept=problem._accept_constraint,
            q_seed=q_seed,
        )
        ok, figures = accept(problem.verifier.model, result.q, task, problem.verifier)
    figures = {**result.checks, **figures, "formulation": o.formulation, "geometry": o.geometry}
    figures.update(
        problem._clearance_figures(
            figures["min_distance_mm"] / M_TO_MM if figures.get("min_distance_mm") is not None else -np.inf
        )
    )
    result.checks = figures
    result.success = bool(result.success and ok)
    if reason:
        result.success, result.status, result.reason = False, "infeasible", reason
    elif not result.success and result.status == "ok":
        result.status, result.reason = "not_solved", "no verified collision-free pose"
    reached = figures.get("orientation_holds", False) and figures["error_mm"] <= o.tolerance_m * M_TO_MM
    if not result.success and not reason and reached:
        # Say what failed: the best pose reached the target but not the clearance asked.
        result.reason += clearance_shortfall(figures)
    result.solve_time_s = time.perf_counter() - t0
    return result


def _pose_lm_stage(
    problem, target: PoseTarget, task: Task, seed: int, q_seed, t0: float
) -> tuple[PoseResult, bool, dict] | None:
    """The kernel's first answer that passes the acceptance and the formulation's constraint: ``(result, ok, figures)``, or None."""
    o = problem.options
    model = problem.verifier.model
    solver = fast_solver(model)
    goal = pose_target_vector(target)
    tol_m, tol_rad = o.tolerance_m, target.orientation_tolerance_rad
    if solver.outside_m(*target.p_W_m.tolist()) > 0:
        return None  # beyond the reach bound: no kernel answer can be on the pose
    rng, start = solver.first_start(seed, q_seed)
    waiting: list[tuple[int, int, np.ndarray, float]] = []  # (box points m, start, plant positions, kernel error)
    checks, steps = 0, 0

    def verified(q: np.ndarray, attempts: int, raw_m: float) -> tuple[PoseResult, bool, dict] | None:
        nonlocal checks
        checks += 1
        ok, figures = accept(model, q, task, problem.verifier)
        if not (ok and problem.constraint_holds(q)):
            return None
        figures.update({"clearance_constraint_holds": True, "stopped_by": "first_verified", "stage": "lm"})
        result = drake_pose_result(
            model, target, q, tolerance_m=tol_m, seed=seed, steps=steps, attempts=attempts, raw_m=raw_m, t0=t0
        )
        return result, ok, figures

    for k in range(1, POSE_LM_STARTS + 1):
        qc, ep, er, it = solver.local(goal, start, max_iterations=POSE_LM_ITERATIONS, converge_m=1e-13)
        steps += it
        if ep <= tol_m and er <= tol_rad:
            q = solver.to_plant(qc)
            m = int(problem._counter.counts(q))
            if m == 0 and checks < POSE_EXACT_CHECKS:
                found = verified(q, k, ep)
                if found is not None:
                    return found
            else:
                waiting.append((m, k, q, ep))
        if rng is None:
            rng = solver.generator(seed)
        start = solver.random_start(rng)
    for _, _, q, ep in sorted(waiting, key=lambda w: (w[0], w[1])):
        if checks >= POSE_EXACT_CHECKS:
            break
        found = verified(q, POSE_LM_STARTS, ep)
        if found is not None:
            return found
    return None
