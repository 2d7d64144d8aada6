"""Inverse kinematics of the arm as Drake ``MathematicalProgram``s.

Two formulations, built once and solved many times (``build_ik`` builds,
``IkProgram.solve_once`` solves from one start, ``solve_ik`` restarts and
verifies):

* ``nelder-mead`` -- the paper's: minimise f = D^2 = ||E(theta) - P||^2
  (Eq. 5, Sect. 2.4.1), an ``InverseKinematics`` position cost solved by
  NLopt's ``LN_NELDERMEAD``.
* ``snopt`` / ``ipopt`` -- the constraint formulation: ``InverseKinematics``
  with a position constraint E(theta) = P on the ``tip`` frame (a feasibility
  problem in ``first`` mode; plus the cost ||theta - theta_seed||^2 in
  ``nearest`` mode), solved by SQP (SNOPT) or interior point (IPOPT).

Every answer is polished by Gauss-Newton steps on the Drake Jacobian (the
solvers stop at ~1e-5 mm; three Newton steps reach ~1e-13 mm, the paper's
precision) and then verified: the position error is recomputed by Drake
forward kinematics from the returned joints, and only an error within
``tolerance_m`` counts as success.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import SolutionResult

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.errors import InputError
from drake_hyperik.ik._acceptance import accept_position
from drake_hyperik.ik._checks import constraint_checks
from drake_hyperik.ik._fast import SOLVER, explain_failure, fast_solver, kernel_answer
from drake_hyperik.ik._program import IkOptions, IkProgram, build_ik
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solvers import program_solver, solve_in_turn
from drake_hyperik.ik._stall import Stall, shortfall
from drake_hyperik.ik._starts import random_configurations, stretched_toward
from drake_hyperik.units import M_TO_MM


def polish(
    model: ArmModel, q: np.ndarray, p_W_target: np.ndarray, *, steps: int = 6, tolerance_m: float = 1e-15
) -> np.ndarray:
    """Gauss-Newton refinement of E(q) = P with minimum-norm steps (Drake Jacobian).

    Stops when the error is below ``tolerance_m`` or stops improving; a step that
    leaves the joint limits is not taken.
    """
    plant, ctx, ee, world = model.plant, model.plant_context, model.tip, model.plant.world_frame()
    lo, hi = model.arm.q_lower, model.arm.q_upper
    q = np.array(q, dtype=float)
    plant.SetPositions(ctx, q)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
    err = ee.CalcPoseInWorld(ctx).translation() - p_W_target
    e = float(np.linalg.norm(err))
    for _ in range(steps):
        if e <= tolerance_m:
            break
        J = plant.CalcJacobianTranslationalVelocity(
            ctx,
            JacobianWrtVariable.kQDot,
            ee,
            np.zeros(3),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            world,
            world,
        )
        J[:, lo == hi] = 0.0  # held joints (a model file's joints off the chain) stay put
        # Minimum-norm step J^T (J J^T)^-1 e, lightly damped against singularity.
        A = J @ J.T
        A[np.diag_indices(3)] += 1e-18
        step = -J.T @ np.linalg.solve(A, err)
        q_new = q + step
        if np.any(q_new < lo) or np.any(q_new > hi):
            break
        plant.SetPositions(ctx, q_new)
        err_new = ee.CalcPoseInWorld(ctx).translation() - p_W_target
        e_new = float(np.linalg.norm(err_new))
        if e_new >= e:
            break
        q, err, e = q_new, err_new, e_new
    return q


def _hit_cap(result) -> bool:
    try:
        return result.get_solution_result() == SolutionResult.kIterationLimit
    except AttributeError:
        return False


def _solve_lm(model, p, options, seed, q_first, accept, t0):
    """The chain kernel (``ik._fast``): its verified answer, an out-of-reach result, or None (fall back).

    The latency path: the kernel's best answer (``kernel_answer``) passes the
    one acceptance (``ik._acceptance.accept_position``, ``accept``'s rules for a
    position: Drake FK within the tolerance, finite joints, limits) and ``accept``
    when given.
    """
    tol = options.tolerance_m
    p, q, raw, steps, attempts, outside = kernel_answer(
        model, p, seed=seed, q_seed=q_first, tolerance_m=tol, max_restarts=max(0, min(options.max_attempts, 1000) - 1)
    )
    ok, figures, tip, err = accept_position(model, q, p, tol)
    if ok and accept is not None:
        ok, extra = accept(q)
        figures.update(extra)
    if not ok and (err <= tol or outside <= 0 or tip is None):
        return None  # not verified (or a check the kernel cannot take failed): the program formulation
    result = IkResult(
        target_m=p,
        q=q,
        success=ok,
        error_m=err,
        tip_m=tip,
        solver=SOLVER,
        iterations=steps,
        attempts=attempts,
        seed=seed,
        error_before_polish_m=raw,
        checks=figures,
        joint_names=fast_solver(model).joint_names,
    )
    if ok:
        figures["stopped_by"] = "first_verified"
    else:  # out of reach: the true closest configuration when it can be constructed (the kernel's may stop short)
        explain_failure(result, model.arm, outside=outside, steps=steps)
        q_far = stretched_toward(model, p)
        if q_far is not None:
            ee = model.tip_position(q_far)
            err_far = float(np.linalg.norm(ee - p))
            if err_far <= result.error_m:
                result.q, result.tip_m, result.error_m = q_far, ee, err_far
        result.checks = constraint_checks(model, result.q)[1]
        result.checks["stopped_by"] = "unreachable"
    result.solve_time_s = time.perf_counter() - t0
    return result


_KERNEL_FIRST = ("auto", "lm")
_DEFAULT_OPTIONS = IkOptions()  # read only: solve_ik never changes the options it is given


def _first_start(arm, rng, q_ref, q_seed, q_start) -> np.ndarray:
    """The first local solve's start: ``q_start``, else ``q_seed``, else a seeded random one.

    The zero configuration is the stretched-out singular one, so a default
    solve starts from a random point instead.
    """
    if q_start is not None:
        return np.asarray(q_start, dtype=float)
    return q_ref if q_seed is not None else random_configurations(arm, rng, 1)[0]


def _verify(model, q, p, options, checks_of, accept) -> tuple[bool, float, dict]:
    """Verify one candidate from its joints: ``(ok, error (m), figures)``.

    Position error by Drake FK within ``tolerance_m``, finite joints, the
    limits and approach angle (``checks_of``), then ``accept`` if given.
    """
    err = model.position_error_m(q, p)
    ok = err <= options.tolerance_m and bool(np.all(np.isfinite(q)))
    held, figures = checks_of(q)
    ok = ok and held
    if ok and accept is not None:
        ok, extra = accept(q)
        figures.update(extra)
    return ok, err, figures


def _restart(model, prog, p, options, *, rng, start, q_ref, nearest, checks_of, accept, outside, t0):
    """Local solves from ``start`` then seeded random starts, until a count or the budget ends them.

    Returns:
        ``(best, best_any, attempts, stopped_by, at_cap)``: ``best`` the verified
        candidate closest to ``q_ref`` as ``(score, q, raw_error, history,
        figures)`` or None; ``best_any`` the closest configuration found,
        verified or not, as ``(error, q, raw_error, history, figures,
        hit_cap)``; ``at_cap`` the attempts whose solve stopped at the
        solver's iteration cap.
    """
    arm = model.arm
    best = None
    best_any = None
    attempts = 0
    limit = options.nearest_attempts if nearest else options.max_attempts
    stopped_by = "attempts"
    stall = Stall(0 if nearest else options.stall_attempts)
    at_cap = 0
    while attempts < limit:
        attempts += 1
        q, solver_result, history = prog.solve_once(start)
        capped = _hit_cap(solver_result)
        at_cap += capped
        raw_err = model.position_error_m(q, p)
        if options.polish:
            q = polish(model, q, p)
        ok, err, figures = _verify(model, q, p, options, checks_of, accept)
        short = shortfall(err <= options.tolerance_m, err / options.tolerance_m, figures)
        if best_any is None or stall.better(short):  # the closest, or at the target the least clearance missing
            best_any = (err, q, raw_err, history, figures, capped)
        if not ok and stall.update(short):
            stopped_by = "stalled"
            break
        if ok:
            score = float(np.linalg.norm(q - q_ref))
            if best is None or score < best[0]:
                best = (score, q, raw_err, history, figures)
            if not nearest:
                stopped_by = "first_verified"
                break
        if outside > 0 and attempts >= 3:
            stopped_by = "unreachable"
            break  # out of reach: a few tries, then the constructed closest configuration
        if time.perf_counter() - t0 >= options.time_budget_s and attempts < limit:
            stopped_by = "time_budget"
            break
        start = random_configurations(arm, rng, 1)[0]
    return best, best_any, attempts, stopped_by, at_cap


def _explain_failure(result: IkResult, arm, p, *, outside, capped, stopped_by, attempts, elapsed) -> None:
    """Set ``status`` and ``reason`` of a result with no verified solution."""
    if outside > 0:
        result.status = "unreachable"
        dist = float(np.linalg.norm(p - arm.shoulder_m))
        result.reason = (
            f"target is {dist * M_TO_MM:.3f} mm from the shoulder, beyond the arm's reach "
            f"of {arm.reach_m * M_TO_MM:.3f} mm; closest configuration reported"
        )
        return
    result.status = "not_converged" if capped else "not_solved"
    budget = "the time budget" if stopped_by == "time_budget" else f"{attempts} attempts"
    if stopped_by == "stalled":
        budget += " (the last ones made no progress)"
    result.reason = (
        f"no verified solution in {budget} ({elapsed:.3f} s); best error {result.error_m * M_TO_MM:.3g} mm"
        + ("; its solve stopped at the iteration cap unconverged" if capped else "")
    )


def _closest_of(model, p, best_any, checks_of):
    """``best_any``, or the arm stretched at the out-of-reach target ``p`` when that is no farther."""
    q_far = stretched_toward(model, p)
    if q_far is not None:
        err_far = model.position_error_m(q_far, p)
        if err_far <= best_any[0]:
            return (err_far, q_far, err_far, None, checks_of(q_far)[1], False)
    return best_any


def _ik_result(model, p, options, *, best, best_any, attempts, elapsed, seed, stopped_by, outside, nearest) -> IkResult:
    """The ``IkResult`` of the chosen candidate (``best``, else ``best_any``), FK recomputed from its joints."""
    arm = model.arm
    chosen = best if best is not None else best_any
    q, raw_err, history, figures = chosen[1], chosen[2], chosen[3], chosen[4]
    ee = model.tip_position(q)
    result = IkResult(
        target_m=p,
        q=q,
        success=best is not None,
        error_m=float(np.linalg.norm(ee - p)),
        tip_m=ee,
        solver=options.solver,
        iterations=len(history) if history is not None else None,
        attempts=attempts,
        solve_time_s=elapsed,
        seed=seed,
        history_mm2=history,
        error_before_polish_m=raw_err,
        checks=dict(figures),
        joint_names=tuple(getattr(model, "joint_names", ())),
    )
    result.checks["stopped_by"] = stopped_by
    if nearest:
        result.checks["nearest_attempts"] = options.nearest_attempts
    if best is None:
        _explain_failure(
            result,
            arm,
            p,
            outside=outside,
            capped=best_any[5],
            stopped_by=stopped_by,
            attempts=attempts,
            elapsed=elapsed,
        )
    return result


def solve_ik(
    model: ArmModel,
    p_W_target,
    *,
    options: IkOptions | None = None,
    seed: int = 0,
    q_seed: np.ndarray | None = None,
    q_start: np.ndarray | None = None,
    program: IkProgram | None = None,
    accept: Callable[[np.ndarray], tuple[bool, dict]] | None = None,
) -> IkResult:
    """Solve IK for one target, restarting from seeded random starts, and verify.

    Counts decide the answer: ``first`` mode stops at the first verified
    solution or after ``max_attempts`` local solves, ``nearest`` mode makes
    ``nearest_attempts`` and keeps the verified one closest to ``q_seed``.
    ``time_budget_s`` is only a safety net (``checks["stopped_by"]`` says
    which limit ended the solve).  A candidate is verified from its joints:
    position error by Drake FK within ``tolerance_m``, the joint limits, the
    approach angle if asked, and ``accept`` if given.  An out-of-reach target
    returns status ``unreachable`` with the true closest configuration (the
    arm stretched at it, ``stretched_toward``) when it can be constructed.

    Args:
        model: The arm model.
        p_W_target: Target position P in the world (m).
        options: Solver settings.
        seed: Seed of the random restarts (recorded in the result).
        q_seed: The reference of ``nearest`` mode, and the first start unless
            ``q_start`` is given (default: a random first start, and the zero
            configuration as reference).
        q_start: The first start, when it differs from ``q_seed``.
        program: A program from ``build_ik`` to reuse (must match ``options``).
        accept: Extra verification of a candidate (the obstacle work passes its
            exact collision check): returns ``(ok, figures)``.

    Returns:
        The verified ``IkResult``; ``success`` is False (with ``status`` and
        ``reason``) when nothing verified was found.

    ``auto`` (the default) and ``lm`` run the chain kernel (``ik._fast``) first
    when the task is one it takes (``first`` mode, no approach axis); when its
    answer does not verify, the constraint formulation: SNOPT (``auto``: then
    IPOPT).  ``result.solver`` names the method that solved it,
    ``result.solver_requested`` the one asked.

    Over 60 lines because of this contract and the signature; the body is two
    numbered steps, each a named helper (``_solve_lm``, ``_solve_program``).
    """
    t0 = time.perf_counter()
    options = options or (program.options if program else _DEFAULT_OPTIONS)
    requested = options.solver
    # 1. auto and lm: the chain kernel first, when the task is one it takes; its verified answer.
    if requested in _KERNEL_FIRST and options.approach_axis is None and options.solve_type == "first":
        fast = _solve_lm(model, p_W_target, options, seed, q_start if q_start is not None else q_seed, accept, t0)
        if fast is not None:
            fast.solver_requested = requested
            return fast
    p = np.asarray(p_W_target, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InputError("target", p_W_target, "must be three finite numbers")

    # 2. The MathematicalProgram formulation: the one asked, or auto's SNOPT then IPOPT.
    def solve(opts, k):
        reuse = program if program is not None and program_solver(program.options.solver) == opts.solver else None
        return _solve_program(
            model, p, opts, seed=seed, q_seed=q_seed, q_start=q_start, program=reuse, accept=accept, t0=t0
        )

    result = solve_in_turn(requested, options, solve)
    result.solve_time_s = time.perf_counter() - t0
    return result


def _solve_program(model, p, options, *, seed, q_seed, q_start, program, accept, t0) -> IkResult:
    """Restarts of one ``MathematicalProgram`` formulation (``options.solver``), verified."""
    arm = model.arm
    # 1. The reference configuration and the verification of a candidate.
    rng = np.random.default_rng(seed)
    q_ref = np.zeros(arm.num_positions) if q_seed is None else np.asarray(q_seed, dtype=float)
    q_ref = np.clip(q_ref, arm.q_lower, arm.q_upper)
    nearest = options.solve_type == "nearest"
    ref_for_checks = q_ref if nearest else None

    checks_of = functools.partial(
        constraint_checks,
        model,
        approach_axis=options.approach_axis,
        approach_angle_rad_max=options.approach_angle_rad,
        q_ref=ref_for_checks,
    )
    # 2. The program, re-targeted, and the restarts.
    outside = arm.distance_to_workspace_m(p)
    prog = program or build_ik(model, options)
    prog.set_target(p, q_ref)
    start = _first_start(arm, rng, q_ref, q_seed, q_start)
    best, best_any, attempts, stopped_by, at_cap = _restart(
        model,
        prog,
        p,
        options,
        rng=rng,
        start=start,
        q_ref=q_ref,
        nearest=nearest,
        checks_of=checks_of,
        accept=accept,
        outside=outside,
        t0=t0,
    )
    # 3. Out of reach: the constructed closest configuration if it is closer.
    if best is None and outside > 0:
        best_any = _closest_of(model, p, best_any, checks_of)
    elapsed = time.perf_counter() - t0

    # 4. The result, its figures recomputed from the chosen joints; the attempts the iteration cap stopped.
    result = _ik_result(
        model,
        p,
        options,
        best=best,
        best_any=best_any,
        attempts=attempts,
        elapsed=elapsed,
        seed=seed,
        stopped_by=stopped_by,
        outside=outside,
        nearest=nearest,
    )
    result.checks["attempts_at_cap"] = at_cap
    return result
