"""6-D pose IK: the tool point at a position *and* the tip frame at an orientation.

The position-only problem (Eq. 5) of ``ik._solve`` extended by an orientation
target R_WT (a roll-pitch-yaw in the scenario files), with a tolerance on the
angle between the tip frame's orientation R_WE and R_WT.  ``build_pose_ik``
builds the program, ``PoseProgram.solve_once`` solves it from one start and
``solve_pose_ik`` restarts, polishes and verifies.  Two formulations:

* ``snopt`` / ``ipopt`` -- constraints: ``AddPositionConstraint`` E(theta) = P
  and ``AddOrientationConstraint`` angle(R_WE, R_WT) <= theta_bound with
  theta_bound the target's orientation tolerance (a feasibility problem in
  ``first`` mode; plus ||theta - theta_seed||^2 in ``nearest`` mode).
* ``nelder-mead`` -- the paper's simplex search on a weighted pose error,

      f = |E(theta) - P|_mm^2 + 2 w (1 - cos angle) ~= |dp|_mm^2 + w angle_rad^2

  (Drake's ``PositionCost`` and ``OrientationCost``; 2 (1 - cos a) = a^2 +
  O(a^4)).  The weight ``w`` (mm^2 per rad^2) defaults to (reach_mm / pi)^2:
  half a turn of orientation error costs as much as a position error of the
  arm's whole reach, so neither term swamps the other on any arm size.

Every answer is polished by Gauss-Newton steps on the 6 x N Drake Jacobian
(angular rows: the world-frame rotation error log(R_WE R_WT^T); translational
rows: the position error), then verified from the returned joints: the
position error (Drake FK of the tool point) within ``tolerance_m`` and the
orientation error (the angle of R_WT^T R_WE) within the target's tolerance.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.tree import JacobianWrtVariable

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.ik._checks import kernel_limit_checks
from drake_hyperik.ik._fast_pose import solve_pose_ik_fast
from drake_hyperik.ik._pose_target import (
    PoseResult,
    PoseTarget,
    orientation_error_rad,
)
from drake_hyperik.ik._program import IkOptions
from drake_hyperik.ik._solve import random_configurations
from drake_hyperik.ik._solvers import make_solver, solve_in_turn
from drake_hyperik.units import M_TO_MM, rad_to_deg


def _rotation_error_W(R_WE: RotationMatrix, R_WT: RotationMatrix) -> np.ndarray:
    """The world-frame rotation vector log(R_WE R_WT^T) (rad)."""
    quat = (R_WE @ R_WT.inverse()).ToQuaternion()
    v, w = quat.xyz(), quat.w()
    if w < 0:
        v, w = -v, -w
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return 2.0 * v
    return (2.0 * math.atan2(n, w) / n) * v


def default_orientation_weight_mm2(arm) -> float:
    """Nelder-Mead's w (mm^2 per rad^2): (reach_mm / pi)^2, or (1000 / pi)^2 if the reach is unbounded."""
    reach_mm = arm.reach_m * M_TO_MM if math.isfinite(arm.reach_m) else 1000.0
    return (reach_mm / math.pi) ** 2


class PoseProgram:
    """The pose IK program of one model and one target (build with ``build_pose_ik``).

    ``prog`` is the ``MathematicalProgram``, ``q`` its decision variables;
    ``position_binding`` and ``orientation_binding`` the two constraints (or
    costs, for Nelder-Mead).
    """

    def __init__(
        self,
        model,
        target: PoseTarget,
        options: IkOptions,
        *,
        q_reference: np.ndarray | None = None,
        orientation_weight_mm2: float | None = None,
        max_solver_iterations: int | None = None,
    ):
        if options.approach_axis is not None:
            raise Unsupported(
                "approach_axis",
                options.approach_axis,
                "cannot be combined with a pose target: the pose fixes the orientation",
            )
        self.model, self.target, self.options = model, target, options
        plant, world = model.plant, model.plant.world_frame()
        self.ik = InverseKinematics(plant, model.plant_context, with_joint_limits=model.arm.has_limits)
        self.prog = self.ik.get_mutable_prog()
        self.q = self.ik.q()
        p, R = target.p_W_m, target.R_WT
        self.orientation_weight_mm2 = None
        if options.solver == "nelder-mead":
            w = orientation_weight_mm2 or default_orientation_weight_mm2(model.arm)
            self.orientation_weight_mm2 = float(w)
            self.position_binding = self.ik.AddPositionCost(
                model.tip,
                np.zeros(3),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                world,
                p,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                np.eye(3) * M_TO_MM**2,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            )
            self.orientation_binding = self.ik.AddOrientationCost(world, R, model.tip, RotationMatrix(), 2.0 * w)
        else:
            self.position_binding = self.ik.AddPositionConstraint(model.tip, np.zeros(3), world, p, p)  # type: ignore[assignment, arg-type]  # a cost or a constraint; pydrake stub: shape-less ndarray
            self.orientation_binding = self.ik.AddOrientationConstraint(  # type: ignore[assignment]  # a cost or a constraint
                world, R, model.tip, RotationMatrix(), target.orientation_tolerance_rad
            )
            if options.solve_type == "nearest":
                n = plant.num_positions()
                ref = np.zeros(n) if q_reference is None else np.asarray(q_reference, dtype=float)
                self.prog.AddQuadraticErrorCost(np.eye(n), ref, self.q)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        self._history: list[float] | None = None
        self.history_weight_mm2 = self.orientation_weight_mm2 or default_orientation_weight_mm2(model.arm)
        if options.history:
            self.prog.AddVisualizationCallback(self._record, self.q)
        self.solver, self.solver_options = make_solver(
            options.solver,
            max_iterations=max_solver_iterations,
            nm_max_evals=options.nm_max_evals,
            nm_xtol_rel=options.nm_xtol_rel,
        )

    def _record(self, q):
        if self._history is not None:
            dp, _, R_WE = _pose_errors(self.model, q, self.target)
            angle = orientation_error_rad(R_WE, self.target.R_WT)
            self._history.append(float(dp @ dp) * M_TO_MM**2 + self.history_weight_mm2 * angle**2)

    def solve_once(self, q_start: np.ndarray):
        """One local solve from ``q_start``: ``(q, result, history)``; ``history`` (with
        ``options.history``) is the pose error f = |dp|_mm^2 + w angle^2 (mm^2) per evaluation."""
        if self.options.history:
            self._history = []
        result = self.solver.Solve(self.prog, np.asarray(q_start, dtype=float), self.solver_options)
        history, self._history = self._history, None
        return result.GetSolution(self.q), result, history


def build_pose_ik(model, target: PoseTarget, options: IkOptions | None = None, **kwargs) -> PoseProgram:
    """Build the pose IK program of ``model`` for ``target`` (not yet solved).

    Keyword arguments are ``PoseProgram``'s: ``q_reference``,
    ``orientation_weight_mm2``, ``max_solver_iterations``.
    """
    return PoseProgram(model, target, options or IkOptions(), **kwargs)


def _pose_errors(model, q, target: PoseTarget):
    """(position error vector (m), world rotation error vector (rad), R_WE) at ``q``."""
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    return X.translation() - target.p_W_m, _rotation_error_W(X.rotation(), target.R_WT), X.rotation()


def polish_pose(model, q: np.ndarray, target: PoseTarget, *, steps: int = 8) -> np.ndarray:
    """Gauss-Newton refinement of the pose with minimum-norm least-squares steps on the 6 x N Jacobian.

    Held joints (equal limits) keep their value; a step that leaves the joint
    limits, or does not reduce the error |dp| + reach * |angle|, is not taken.
    """
    plant, ctx, world = model.plant, model.plant_context, model.plant.world_frame()
    lo, hi = model.arm.q_lower, model.arm.q_upper
    scale = model.arm.reach_m if math.isfinite(model.arm.reach_m) else 1.0
    q = np.array(q, dtype=float)
    dp, dw, _ = _pose_errors(model, q, target)
    e = float(np.linalg.norm(dp) + scale * np.linalg.norm(dw))
    for _ in range(steps):
        if e <= 1e-15:
            break
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kQDot, model.tip, np.zeros(3), world, world)
        held = lo == hi
        J[:, held] = 0.0
        # Minimum-norm least-squares step (also for chains of fewer than 6 DOF).
        step = -np.linalg.lstsq(J, np.concatenate([dw, dp]), rcond=None)[0]
        step[held] = 0.0  # exactly: the SVD leaves ~1e-20 in zero columns
        q_new = q + step
        if np.any(q_new < lo) or np.any(q_new > hi):
            break
        dp_new, dw_new, _ = _pose_errors(model, q_new, target)
        e_new = float(np.linalg.norm(dp_new) + scale * np.linalg.norm(dw_new))
        if e_new >= e:
            break
        q, dp, dw, e = q_new, dp_new, dw_new, e_new
    return q


def _check_weight(options: IkOptions, orientation_weight_mm2: float | None) -> None:
    """Refuse an orientation weight with the gradient solvers, or one not finite and > 0."""
    if orientation_weight_mm2 is not None and options.solver != "nelder-mead":
        raise InputError(
            "orientation_weight_mm2",
            orientation_weight_mm2,
            "only applies to nelder-mead; snopt/ipopt constrain the orientation",
        )
    if orientation_weight_mm2 is not None and not (
        math.isfinite(orientation_weight_mm2) and orientation_weight_mm2 > 0
    ):
        raise InputError("orientation_weight_mm2", orientation_weight_mm2, "must be finite and > 0")


def _pose_restarts(model, prog, target: PoseTarget, options: IkOptions, *, rng, start, q_ref, accept, outside, t0):
    """Local solves from ``start`` then seeded random starts, each polished and verified.

    Returns:
        ``(best, best_any, attempts)``: ``best`` the verified candidate closest
        to ``q_ref`` as ``(score, q, raw_error, figures, history)`` or None;
        ``best_any`` the closest candidate by the error in units of the
        tolerances.
    """
    arm = model.arm
    best, best_any, attempts = None, None, 0
    while attempts < options.max_attempts:
        attempts += 1
        q, _, history = prog.solve_once(start)
        dp, dw, _ = _pose_errors(model, q, target)
        raw = float(np.linalg.norm(dp))
        if options.polish and np.all(np.isfinite(q)):
            q = polish_pose(model, q, target)
        dp, _, R_WE = _pose_errors(model, q, target)
        err, ang = float(np.linalg.norm(dp)), orientation_error_rad(R_WE, target.R_WT)
        ok = bool(np.all(np.isfinite(q))) and err <= options.tolerance_m
        ok = ok and ang <= target.orientation_tolerance_rad
        figures = {}
        if ok and accept is not None:
            ok, figures = accept(q)
        # Closest so far, by the error in units of the tolerances.
        score_any = err / options.tolerance_m + ang / target.orientation_tolerance_rad
        if best_any is None or score_any < best_any[0]:
            best_any = (score_any, q, raw, figures, history)
        if ok:
            score = float(np.linalg.norm(q - q_ref))
            if best is None or score < best[0]:
                best = (score, q, raw, figures, history)
            if options.solve_type == "first":
                break
        if time.perf_counter() - t0 >= options.time_budget_s:
            break
        if outside > 0 and attempts >= 3:
            break
        start = random_configurations(arm, rng, 1)[0]
    return best, best_any, attempts


def _pose_result(
    model, target: PoseTarget, options: IkOptions, prog, *, chosen, success: bool, attempts, elapsed, seed, outside
) -> PoseResult:
    """The ``PoseResult`` of ``chosen``, both errors recomputed by Drake FK from its joints."""
    arm = model.arm
    _, q, raw, figures, history = chosen
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    err = float(np.linalg.norm(X.translation() - target.p_W_m))
    ang = orientation_error_rad(X.rotation(), target.R_WT)
    result = PoseResult(
        target_m=target.p_W_m,
        q=q,
        success=success,
        error_m=err,
        tip_m=X.translation().copy(),
        solver=options.solver,
        attempts=attempts,
        solve_time_s=elapsed,
        seed=seed,
        error_before_polish_m=raw,
        checks=dict(figures),
        history_mm2=history,
        iterations=len(history) if history is not None else None,
        joint_names=tuple(getattr(model, "joint_names", ())),
        pose=target,
        orientation_error_rad=ang,
        ee_rpy_rad=RollPitchYaw(X.rotation()).vector(),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        orientation_weight_mm2=prog.orientation_weight_mm2,
    )
    if not success:
        if outside > 0:
            result.status = "unreachable"
            result.reason = (
                f"target is {outside * M_TO_MM:.3f} mm beyond the arm's reach bound of "
                f"{arm.reach_m * M_TO_MM:.3f} mm; closest configuration reported"
            )
        else:
            result.status = "not_solved"
            result.reason = (
                f"no verified pose in {attempts} attempts ({elapsed:.3f} s); best "
                f"position error {err * M_TO_MM:.3g} mm, orientation error "
                f"{rad_to_deg(ang):.3g} deg"
            )
    return result


def solve_pose_ik(
    model,
    target: PoseTarget,
    *,
    options: IkOptions | None = None,
    seed: int = 0,
    q_seed: np.ndarray | None = None,
    orientation_weight_mm2: float | None = None,
    program: PoseProgram | None = None,
    accept=None,
) -> PoseResult:
    """Solve pose IK for one target, restarting from seeded random starts, and verify.

    Args:
        model: The arm model (``build_model`` or ``build_model_from_file``).
        target: The pose.
        options: Solver settings (``tolerance_m`` bounds the position error).
            ``auto`` (the default) and ``lm`` run the chain kernel
            (``ik._fast_pose.solve_pose_ik_fast``) first when no ``program`` is
            given in ``first`` mode; when its answer does not verify, SNOPT
            (``auto``: then IPOPT).  ``result.solver`` names the one that solved it.
        seed: Seed of the random restarts (recorded in the result).
        q_seed: First start, and the reference of ``nearest`` mode.
        orientation_weight_mm2: Nelder-Mead's w (mm^2/rad^2); default
            ``default_orientation_weight_mm2(model.arm)``.  Refused with the
            gradient solvers, which take the orientation as a constraint.
        program: A program from ``build_pose_ik`` for this model and target, to
            which the caller added constraints (the obstacle work); it must
            match ``options`` (and ``q_seed`` for ``nearest`` mode).
        accept: Extra verification of a candidate: returns ``(ok, figures)``.

    Returns:
        The verified ``PoseResult``: ``success`` only when both the position
        and the orientation error, recomputed by Drake FK from the returned
        joints, are within tolerance (and ``accept`` agrees).
    """
    t0 = time.perf_counter()
    options = options or _DEFAULT_OPTIONS
    _check_weight(options, orientation_weight_mm2)
    requested = options.solver
    # 1. The chain kernel first (auto, lm), when the task is one it takes: no program of
    #    the caller's (its added constraints are the program's), first mode.
    if (
        requested in ("auto", "lm")
        and program is None
        and options.solve_type == "first"
        and options.approach_axis is None
    ):
        fast = _solve_pose_lm(model, target, options, seed, q_seed, accept, t0)
        if fast is not None:
            fast.solver_requested = requested
            return fast

    # 2. The MathematicalProgram formulation: the one asked, or auto's SNOPT then IPOPT.
    def solve(opts, k):
        return _solve_pose_program(
            model,
            target,
            opts,
            seed=seed,
            q_seed=q_seed,
            accept=accept,
            t0=t0,
            orientation_weight_mm2=orientation_weight_mm2,
            program=program if k == 0 else None,
        )

    result = solve_in_turn(requested, options, solve)
    result.solve_time_s = time.perf_counter() - t0
    return result


_DEFAULT_OPTIONS = IkOptions()  # read only


def _solve_pose_lm(model, target: PoseTarget, options: IkOptions, seed, q_seed, accept, t0):
    """The kernel (``ik._fast_pose``): its verified answer, an out-of-reach result, or None (fall back)."""
    r = solve_pose_ik_fast(
        model,
        target,
        seed=seed,
        q_seed=q_seed,
        tolerance_m=options.tolerance_m,
        max_restarts=max(0, min(options.max_attempts, 1000) - 1),
    )
    if r.success:
        holds, figures = kernel_limit_checks(model, r.q)
        r.checks.update(figures)
        if holds and accept is not None:
            holds, figures = accept(r.q)
            r.checks.update(figures)
        if not holds:
            return None
    elif r.status != "unreachable":
        return None
    r.checks["stopped_by"] = "first_verified" if r.success else "unreachable"
    r.solve_time_s = time.perf_counter() - t0
    return r


def _solve_pose_program(
    model, target: PoseTarget, options: IkOptions, *, seed, q_seed, accept, t0, orientation_weight_mm2, program
) -> PoseResult:
    """Restarts of one ``MathematicalProgram`` formulation (``options.solver``), verified."""
    arm = model.arm
    # 1. The reference configuration and the program (built here unless given).
    rng = np.random.default_rng(seed)
    q_ref = np.zeros(arm.num_positions) if q_seed is None else np.asarray(q_seed, dtype=float)
    q_ref = np.clip(q_ref, arm.q_lower, arm.q_upper)
    prog = program or build_pose_ik(
        model, target, options, q_reference=q_ref, orientation_weight_mm2=orientation_weight_mm2
    )
    # 2. The restarts.
    outside = arm.distance_to_workspace_m(target.p_W_m)
    start = q_ref if q_seed is not None else random_configurations(arm, rng, 1)[0]
    best, best_any, attempts = _pose_restarts(
        model, prog, target, options, rng=rng, start=start, q_ref=q_ref, accept=accept, outside=outside, t0=t0
    )
    elapsed = time.perf_counter() - t0
    # 3. Verification from the returned joints, by Drake forward kinematics.
    return _pose_result(
        model,
        target,
        options,
        prog,
        chosen=best if best is not None else best_any,
        success=best is not None,
        attempts=attempts,
        elapsed=elapsed,
        seed=seed,
        outside=outside,
    )
