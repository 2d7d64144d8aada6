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
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.solvers import IpoptSolver, NloptSolver, SnoptSolver, SolverOptions

from drake_hyperik.arm import wrap_angle
from drake_hyperik.errors import InputError
from drake_hyperik.model import ArmModel

__all__ = [
    "SOLVERS",
    "SOLVE_TYPES",
    "IkOptions",
    "IkResult",
    "IkProgram",
    "build_ik",
    "make_gradient_solver",
    "solve_ik",
    "polish",
    "random_configurations",
]

SOLVERS = ("snopt", "ipopt", "nelder-mead")
SOLVE_TYPES = ("first", "nearest")
_M_TO_MM = 1000.0


@dataclasses.dataclass
class IkOptions:
    """Settings of one IK solve (SI units).

    Attributes:
        solver: ``snopt`` (default), ``ipopt`` or ``nelder-mead`` (the paper's).
        solve_type: ``first`` returns the first verified solution; ``nearest``
            keeps solving until ``time_budget_s`` ends and returns the verified
            solution closest to the seed configuration (as TRAC-IK).
        time_budget_s: Wall-time budget per target, seconds.
        max_attempts: Most local solves per target (restarts included).
        tolerance_m: Largest position error that counts as success (1e-9 m =
            1e-6 mm).
        polish: Refine each answer with Gauss-Newton steps.
        history: Record the objective value f = D^2 (mm^2) at every evaluation
            (the convergence plot of Fig. 5); slows the solve.
        approach_axis: Optional world direction the last link must point along.
        approach_angle_rad: Largest angle between the last link and
            ``approach_axis``.
        nm_max_evals: Nelder-Mead evaluation cap per local solve.
        nm_xtol_rel: Nelder-Mead relative step tolerance.
    """

    solver: str = "snopt"
    solve_type: str = "first"
    time_budget_s: float = 1.0
    max_attempts: int = 200
    tolerance_m: float = 1e-9
    polish: bool = True
    history: bool = False
    approach_axis: tuple[float, float, float] | None = None
    approach_angle_rad: float = math.pi
    nm_max_evals: int = 20000
    nm_xtol_rel: float = 1e-10

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise InputError("solver", self.solver, f"is not one of {list(SOLVERS)}")
        if self.solve_type not in SOLVE_TYPES:
            raise InputError("solve_type", self.solve_type, f"is not one of {list(SOLVE_TYPES)}")
        for name in ("time_budget_s", "tolerance_m"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(name, v, "must be finite and > 0")
        if self.max_attempts < 1:
            raise InputError("max_attempts", self.max_attempts, "must be >= 1")
        if self.approach_axis is not None:
            axis = np.asarray(self.approach_axis, dtype=float)
            if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
                raise InputError("approach_axis", self.approach_axis, "must be a non-zero 3-vector")
            if not (0 <= self.approach_angle_rad <= math.pi):
                raise InputError("approach_angle_rad", self.approach_angle_rad, "must be in [0, pi]")
            if self.solver == "nelder-mead":
                raise InputError(
                    "solver",
                    self.solver,
                    "is unconstrained and cannot take an approach constraint; use snopt or ipopt",
                )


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

    @property
    def q_deg_wrapped(self) -> np.ndarray:
        return np.degrees(wrap_angle(self.q))

    def to_json(self) -> dict:
        """A JSON-ready dict in the edge units (mm, degrees)."""
        out = {
            "target_mm": (self.target_m * _M_TO_MM).tolist(),
            "success": bool(self.success),
            "status": self.status,
            "q_rad": self.q.tolist(),
            "q_deg": self.q_deg_wrapped.tolist(),
            "ee_mm": (self.ee_m * _M_TO_MM).tolist(),
            "error_mm": self.error_m * _M_TO_MM,
            "solve_time_s": self.solve_time_s,
            "solver": self.solver,
            "iterations": self.iterations,
            "attempts": self.attempts,
            "seed": self.seed,
        }
        if self.error_before_polish_m is not None:
            out["error_before_polish_mm"] = self.error_before_polish_m * _M_TO_MM
        if self.reason:
            out["reason"] = self.reason
        if self.history_mm2 is not None:
            out["history_mm2"] = self.history_mm2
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


class IkProgram:
    """An IK program for one arm model, built once and re-targeted per solve.

    Build it with ``build_ik``.  ``prog`` is the ``MathematicalProgram``;
    ``position_binding`` the position constraint (or cost, for Nelder-Mead);
    ``q`` its decision variables.  ``extra`` is a hook for callers (the
    obstacle work) that add constraints before solving.
    """

    def __init__(self, model: ArmModel, options: IkOptions, max_solver_iterations: int | None = None):
        self.model = model
        self.options = options
        plant = model.plant
        self.ik = InverseKinematics(plant, model.plant_context, with_joint_limits=model.arm.has_limits)
        self.prog = self.ik.get_mutable_prog()
        self.q = self.ik.q()
        self.target_m = np.zeros(3)
        world = plant.world_frame()
        if options.solver == "nelder-mead":
            # Eq. (5), in mm^2 so the simplex tolerances act on the paper's scale.
            self.position_binding = self.ik.AddPositionCost(
                model.ee, np.zeros(3), world, self.target_m, np.eye(3) * _M_TO_MM**2
            )
        else:
            self.position_binding = self.ik.AddPositionConstraint(
                model.ee, np.zeros(3), world, self.target_m, self.target_m
            )
        self.seed_cost = None
        if options.solve_type == "nearest" and options.solver != "nelder-mead":
            n = plant.num_positions()
            self.seed_cost = self.prog.AddQuadraticErrorCost(np.eye(n), np.zeros(n), self.q)
        if options.approach_axis is not None:
            axis = np.asarray(options.approach_axis, dtype=float)
            self.ik.AddAngleBetweenVectorsConstraint(
                world, axis / np.linalg.norm(axis), model.ee, np.array([1.0, 0.0, 0.0]),
                0.0, options.approach_angle_rad,
            )
        self._history: list[float] | None = None
        if options.history:
            self.prog.AddVisualizationCallback(self._record, self.q)
        self.solver, self.solver_options = _make_solver(options, max_solver_iterations)

    def _record(self, q):
        if self._history is not None:
            e = self.model.ee_position(q) - self.target_m
            self._history.append(float(e @ e) * _M_TO_MM**2)

    def set_target(self, p_W_target: np.ndarray, q_seed: np.ndarray | None = None):
        """Re-target the program to P (and the nearest-mode cost to ``q_seed``)."""
        self.target_m = np.array(p_W_target, dtype=float)
        ev = self.position_binding.evaluator()
        if self.options.solver == "nelder-mead":
            # A PositionCost cannot be re-targeted: replace it.
            self.prog.RemoveCost(self.position_binding)
            self.position_binding = self.ik.AddPositionCost(
                self.model.ee, np.zeros(3), self.model.plant.world_frame(), self.target_m,
                np.eye(3) * _M_TO_MM**2,
            )
        else:
            ev.set_bounds(self.target_m, self.target_m)
        if self.seed_cost is not None and q_seed is not None:
            q_seed = np.asarray(q_seed, dtype=float)
            self.seed_cost.evaluator().UpdateCoefficients(
                2 * np.eye(len(q_seed)), -2 * q_seed, float(q_seed @ q_seed)
            )

    def solve_once(self, q_start: np.ndarray):
        """One local solve from ``q_start``: ``(q, result, history)``."""
        if self.options.history:
            self._history = []
        result = self.solver.Solve(self.prog, np.asarray(q_start, dtype=float), self.solver_options)
        history, self._history = self._history, None
        return result.GetSolution(self.q), result, history


def make_gradient_solver(name: str, *, max_iterations: int | None = None, ipopt_tol: float = 1e-10):
    """SNOPT or IPOPT with the project's options: ``(solver, SolverOptions)``.

    Args:
        name: ``snopt`` or ``ipopt``.
        max_iterations: Optional cap (SNOPT major iterations, IPOPT ``max_iter``).
        ipopt_tol: IPOPT's convergence tolerance.
    """
    opts = SolverOptions()
    if name == "snopt":
        solver = SnoptSolver()
        if max_iterations:
            opts.SetOption(solver.id(), "Major iterations limit", int(max_iterations))
    elif name == "ipopt":
        solver = IpoptSolver()
        opts.SetOption(solver.id(), "print_level", 0)
        opts.SetOption(solver.id(), "tol", ipopt_tol)
        if max_iterations:
            opts.SetOption(solver.id(), "max_iter", int(max_iterations))
    else:
        raise InputError("solver", name, "is not one of ['snopt', 'ipopt']")
    if not solver.available() or not solver.enabled():
        raise InputError("solver", name, "is not available in this Drake build")
    return solver, opts


def _make_solver(options: IkOptions, max_iterations: int | None = None):
    if options.solver != "nelder-mead":
        return make_gradient_solver(options.solver, max_iterations=max_iterations)
    solver = NloptSolver()
    opts = SolverOptions()
    opts.SetOption(solver.id(), "algorithm", "LN_NELDERMEAD")
    opts.SetOption(solver.id(), "max_eval", int(options.nm_max_evals))
    opts.SetOption(solver.id(), "xtol_rel", float(options.nm_xtol_rel))
    if not solver.available() or not solver.enabled():
        raise InputError("solver", options.solver, "is not available in this Drake build")
    return solver, opts


def build_ik(model: ArmModel, options: IkOptions | None = None, *,
             max_solver_iterations: int | None = None) -> IkProgram:
    """Build the IK program of ``model`` (not yet targeted or solved).

    Args:
        max_solver_iterations: Optional SNOPT/IPOPT iteration cap.
    """
    return IkProgram(model, options or IkOptions(), max_solver_iterations)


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
    )
    if best is None:
        if outside > 0:
            result.status = "unreachable"
            dist = float(np.linalg.norm(p - arm.shoulder_m))
            result.reason = (
                f"target is {dist * _M_TO_MM:.3f} mm from the shoulder, beyond the arm's reach "
                f"of {arm.reach_m * _M_TO_MM:.3f} mm; closest configuration reported"
            )
        else:
            result.status = "not_solved"
            result.reason = (
                f"no verified solution in {attempts} attempts ({elapsed:.3f} s); "
                f"best error {err * _M_TO_MM:.3g} mm"
            )
    if best is not None and options.approach_axis is not None:
        result.checks["approach_angle_deg"] = math.degrees(_approach_ok(model, q, options)[1])
    return result
