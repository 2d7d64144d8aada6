"""Inverse kinematics of the arm as Drake ``MathematicalProgram``s.

Two formulations, built once and solved many times (``build_ik`` builds,
``IkProgram.solve_once`` solves from one start, ``solve_ik`` restarts and
verifies):

* ``nelder-mead`` -- the paper's: minimise f = D^2 = ||E(theta) - P||^2
  (Eq. 5, Sect. 2.4.1), an ``InverseKinematics`` position cost solved by
  NLopt's ``LN_NELDERMEAD``.
* ``snopt`` / ``ipopt`` -- the constraint formulation: ``InverseKinematics``
  with a position constraint E(theta) = P on the ``ee`` frame (a feasibility
  problem in ``first`` mode; plus the cost ||theta - theta_seed||^2 in
  ``nearest`` mode), solved by SQP (SNOPT) or interior point (IPOPT).

Every answer is polished by Gauss-Newton steps on the Drake Jacobian (the
solvers stop at ~1e-5 mm; three Newton steps reach ~1e-13 mm, the paper's
precision) and then verified: the position error is recomputed by Drake
forward kinematics from the returned joints, and only an error within
``tolerance_m`` counts as success.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from drake_hyperik.arm.kinematics import wrap_angle
from drake_hyperik.arm.plant import ArmModel
from drake_hyperik.errors import InputError
from drake_hyperik.ik.program import IkOptions, IkProgram, build_ik
from drake_hyperik.units import M_TO_MM

__all__ = ["IkResult", "solve_ik", "polish", "random_configurations"]



@dataclasses.dataclass
class IkResult:
    """One target's answer, verified.

    Attributes:
        target_m: The target P (m).
        q: Joint angles theta (rad), as returned (not wrapped).
        success: Verified: error within tolerance (and every other check).
        error_m: ||E(q) - P|| recomputed by Drake forward kinematics (m).
        ee_m: E(q) by Drake forward kinematics (m).
        solver: Solver name.
        iterations: Objective/constraint evaluations of the successful local
            solve when ``history`` is on (the solvers report no iteration count
            through Drake), else None.
        attempts: Local solves made.
        solve_time_s: Wall time of the whole solve (restarts included).
        seed: The random seed of the restarts.
        history_mm2: f = D^2 (mm^2) per evaluation, when recorded.
        status: ``solved``, ``unreachable``, ``infeasible`` or ``not_solved``.
        reason: Human-readable reason when not solved.
        error_before_polish_m: The solver's own error, before polishing.
        checks: Extra verification figures (collision clearance etc.).
    """

    target_m: np.ndarray
    q: np.ndarray
    success: bool
    error_m: float
    ee_m: np.ndarray
    solver: str
    iterations: int | None = None
    attempts: int = 0
    solve_time_s: float = 0.0
    seed: int | None = None
    history_mm2: list[float] | None = None
    status: str = "solved"
    reason: str = ""
    error_before_polish_m: float | None = None
    checks: dict = dataclasses.field(default_factory=dict)
    joint_names: tuple[str, ...] = ()  # one per entry of q, Drake's position order

    @property
    def q_deg_wrapped(self) -> np.ndarray:
        return np.degrees(wrap_angle(self.q))

    def to_json(self) -> dict:
        """A JSON-ready dict in the edge units (mm, degrees)."""
        out = {
            "target_mm": (self.target_m * M_TO_MM).tolist(),
            "success": bool(self.success),
            "status": self.status,
            "q_rad": self.q.tolist(),
            "q_deg": self.q_deg_wrapped.tolist(),
            "ee_mm": (self.ee_m * M_TO_MM).tolist(),
            "error_mm": self.error_m * M_TO_MM,
            "solve_time_s": self.solve_time_s,
            "solver": self.solver,
            "iterations": self.iterations,
            "attempts": self.attempts,
            "seed": self.seed,
        }
        if self.error_before_polish_m is not None:
            out["error_before_polish_mm"] = self.error_before_polish_m * M_TO_MM
        if self.reason:
            out["reason"] = self.reason
        if self.history_mm2 is not None:
            out["history_mm2"] = self.history_mm2
        if self.joint_names:
            out["joint_names"] = list(self.joint_names)
        out.update(self.checks)
        return out


def random_configurations(arm, rng: np.random.Generator, count: int) -> np.ndarray:
    """Uniform start points: within the joint limits, or [-pi, pi] where a joint has none."""
    lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -math.pi)
    hi = np.where(np.isfinite(arm.q_upper), arm.q_upper, math.pi)
    return rng.uniform(lo, hi, size=(count, arm.num_joints))


def polish(model: ArmModel, q: np.ndarray, p_W_target: np.ndarray, *, steps: int = 6,
           tolerance_m: float = 1e-15) -> np.ndarray:
    """Gauss-Newton refinement of E(q) = P with minimum-norm steps (Drake Jacobian).

    Stops when the error is below ``tolerance_m`` or stops improving; a step that
    leaves the joint limits is not taken.
    """
    plant, ctx, ee, world = model.plant, model.plant_context, model.ee, model.plant.world_frame()
    lo, hi = model.arm.q_lower, model.arm.q_upper
    q = np.array(q, dtype=float)
    plant.SetPositions(ctx, q)
    err = ee.CalcPoseInWorld(ctx).translation() - p_W_target
    e = float(np.linalg.norm(err))
    for _ in range(steps):
        if e <= tolerance_m:
            break
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kQDot, ee, np.zeros(3), world, world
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


def _approach_ok(model: ArmModel, q, options: IkOptions) -> tuple[bool, float | None]:
    if options.approach_axis is None:
        return True, None
    model.plant.SetPositions(model.plant_context, q)
    x_W = model.ee.CalcPoseInWorld(model.plant_context).rotation().matrix()[:, 0]
    axis = np.asarray(options.approach_axis, dtype=float)
    angle = math.acos(max(-1.0, min(1.0, float(x_W @ axis) / np.linalg.norm(axis))))
    return angle <= options.approach_angle_rad + 1e-9, angle


def solve_ik(
    model: ArmModel,
    p_W_target,
    *,
    options: IkOptions | None = None,
    seed: int = 0,
    q_seed: np.ndarray | None = None,
    program: IkProgram | None = None,
    accept: Callable[[np.ndarray], tuple[bool, dict]] | None = None,
) -> IkResult:
    """Solve IK for one target, restarting from seeded random starts, and verify.

    Args:
        model: The arm model.
        p_W_target: Target position P in the world (m).
        options: Solver settings.
        seed: Seed of the random restarts (recorded in the result).
        q_seed: First start, and the reference of ``nearest`` mode (default: a
            random first start, and the zero configuration as reference).
        program: A program from ``build_ik`` to reuse (must match ``options``).
        accept: Extra verification of a candidate (the obstacle work passes its
            exact collision check): returns ``(ok, figures)``.

    Returns:
        The verified ``IkResult``; ``success`` is False (with ``status`` and
        ``reason``) when nothing verified was found within the budget.
    """
    options = options or (program.options if program else IkOptions())
    t0 = time.perf_counter()
    arm = model.arm
    p = np.asarray(p_W_target, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise InputError("target", p_W_target, "must be three finite numbers")
    rng = np.random.default_rng(seed)
    q_ref = np.zeros(arm.num_joints) if q_seed is None else np.asarray(q_seed, dtype=float)
    q_ref = np.clip(q_ref, arm.q_lower, arm.q_upper)

    outside = arm.distance_to_workspace_m(p)
    prog = program or build_ik(model, options)
    prog.set_target(p, q_ref)

    best = None  # (score, q, raw_error, history)
    best_any = None  # closest configuration found, verified or not
    attempts = 0
    # The zero configuration is the stretched-out singular one: start a
    # default solve from a random point instead.
    start = q_ref if q_seed is not None else random_configurations(arm, rng, 1)[0]
    while attempts < options.max_attempts:
        attempts += 1
        q, _, history = prog.solve_once(start)
        raw_err = model.position_error_m(q, p)
        if options.polish:
            q = polish(model, q, p)
        err = model.position_error_m(q, p)
        ok = err <= options.tolerance_m and bool(np.all(np.isfinite(q)))
        ok = ok and _approach_ok(model, q, options)[0]
        figures = {}
        if ok and accept is not None:
            ok, figures = accept(q)
        if best_any is None or err < best_any[0]:
            best_any = (err, q, raw_err, history, figures)
        if ok:
            score = float(np.linalg.norm(q - q_ref))
            if best is None or score < best[0]:
                best = (score, q, raw_err, history, figures)
            if options.solve_type == "first":
                break
        if time.perf_counter() - t0 >= options.time_budget_s:
            break
        if outside > 0 and attempts >= 3:
            break  # out of reach: a few tries give the closest configuration
        start = random_configurations(arm, rng, 1)[0]
    elapsed = time.perf_counter() - t0

    chosen = best if best is not None else best_any
    _, q, raw_err, history, figures = chosen
    ee = model.ee_position(q)
    err = float(np.linalg.norm(ee - p))
    result = IkResult(
        target_m=p,
        q=q,
        success=best is not None,
        error_m=err,
        ee_m=ee,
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
    if best is None:
        if outside > 0:
            result.status = "unreachable"
            dist = float(np.linalg.norm(p - arm.shoulder_m))
            result.reason = (
                f"target is {dist * M_TO_MM:.3f} mm from the shoulder, beyond the arm's reach "
                f"of {arm.reach_m * M_TO_MM:.3f} mm; closest configuration reported"
            )
        else:
            result.status = "not_solved"
            result.reason = (
                f"no verified solution in {attempts} attempts ({elapsed:.3f} s); "
                f"best error {err * M_TO_MM:.3g} mm"
            )
    if best is not None and options.approach_axis is not None:
        result.checks["approach_angle_deg"] = math.degrees(_approach_ok(model, q, options)[1])
    return result
