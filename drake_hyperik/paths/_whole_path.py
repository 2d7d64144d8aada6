"""Whole-path optimisation (beyond the paper): every waypoint in one program.

    minimise  sum_k ||q_{k+1} - q_k||^2  (+ ||q_0 - q_home||^2 with a home)
    subject to  E(q_k) = P_k  for every waypoint k      (Eq. 8 at each waypoint)
                (with obstacles) d(q_k) >= clearance    (the constraint formulation)

warm-started from the sequential answer of ``redundancy.solve_path``, which
minimises each step greedily; this program trades steps against each other.

``WholePathProgram`` is the problem as one Drake ``MathematicalProgram``
(``PositionConstraint`` and ``MinimumDistanceLowerBoundConstraint`` per waypoint)
for IPOPT or SNOPT.  On a 100-waypoint path that is 900 variables, and their
quasi-Newton Hessians need thousands of iterations (IPOPT ~10 s; SNOPT, whose
reduced Hessian has ~600 superbasics, minutes).  The default solver,
``newton_whole_path``, is Newton's method on the same problem's KKT conditions
with its structure used: the Hessian of the Lagrangian is exact (the cost's, plus
each waypoint's sum_i lambda_i d^2 E_i / dq^2 from the chain's axes), each
waypoint's linearised constraint is eliminated in its null space, and the reduced
system, block tridiagonal in the waypoints, is solved by block Cholesky in O(N),
all compiled; an l1 merit line search with a second-order correction globalises
it.  Without obstacles it converges quadratically in about five iterations
(tens of ms for 100 waypoints).  With obstacles, the clearance is the
margin m = 1 - y >= 0 of Drake's ``MinimumDistanceLowerBoundConstraint`` (y <= 1),
handled by an active set (waypoints on the boundary carry dm/dq as one more
row); a remembered Levenberg shift where the reduced Hessian is indefinite, raised
until the step fits a trust region, make it converge there too (18 to 20 iterations on
the paper's scenes with obstacles, capped at 100, and reported).  The solver is
``paths._whole_path_newton``; it keeps the joint limits as active-set bounds, and an
answer outside them is rejected all the same.

Every answer is polished with Drake's Jacobian and verified with Drake FK and
exact distances (at and between waypoints) before it replaces the sequential
one; otherwise the sequential answer stays and ``extra`` says why.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.inverse_kinematics import (
    MinimumDistanceLowerBoundConstraint,
    PositionConstraint,
)
from pydrake.solvers import MathematicalProgram

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.errors import Unsupported
from drake_hyperik.ik._solve import polish
from drake_hyperik.paths._check import ObstacleCheck, accept_waypoint
from drake_hyperik.paths._options import PathOptions, make_path_solver, refuse_held_tool
from drake_hyperik.paths._solution import PathSolution, joint_motion
from drake_hyperik.paths._tasks import TaskPath
from drake_hyperik.paths._verify import clearance_between
from drake_hyperik.paths._whole_path_newton import newton_whole_path


class WholePathProgram:
    """All waypoints in one ``MathematicalProgram`` (for IPOPT or SNOPT).

    ``Q`` holds the decision variables, one row per waypoint; each row carries
    its waypoint's position equality (Eq. 8), the joint limits, and with
    obstacles the minimum-distance lower bound.
    """

    def __init__(self, model: ArmModel, path: TaskPath, count: int, q_home: np.ndarray | None, options: PathOptions):
        plant, ctx = model.plant, model.plant_context
        n = plant.num_positions()
        self.model, self.options = model, options
        self.prog = MathematicalProgram()
        self.Q = self.prog.NewContinuousVariables(count, n, "q")
        step = np.block([[np.eye(n), -np.eye(n)], [-np.eye(n), np.eye(n)]]) * 2
        for k in range(count - 1):
            self.prog.AddQuadraticCost(
                step,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                np.zeros(2 * n),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                np.concatenate([self.Q[k], self.Q[k + 1]]),
                is_convex=True,
            )
        if q_home is not None:
            self.prog.AddQuadraticErrorCost(np.eye(n), np.asarray(q_home, dtype=float), self.Q[0])  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        world = plant.world_frame()
        self.position_bindings = []
        for k in range(count):
            p = path.waypoints_m[k]
            c = PositionConstraint(plant, world, p, p, model.tip, np.zeros(3), ctx)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            self.position_bindings.append(self.prog.AddConstraint(c, self.Q[k]))
            if model.arm.has_limits:
                self.prog.AddBoundingBoxConstraint(model.arm.q_lower, model.arm.q_upper, self.Q[k])  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            if model.obstacle_geometry_ids:
                d = MinimumDistanceLowerBoundConstraint(
                    plant, options.min_clearance_m, ctx, influence_distance_offset=options.influence_m
                )
                self.prog.AddConstraint(d, self.Q[k])
        solver = options.whole_path_solver if options.whole_path_solver != "newton" else "ipopt"
        self.solver, self.solver_options = make_path_solver(solver, options.whole_path_max_iterations)

    def solve(self, q_init: np.ndarray):
        """Solve from the configurations ``q_init`` ``(count, n)``: ``(Q, result)``."""
        result = self.solver.Solve(self.prog, np.asarray(q_init, dtype=float).ravel(), self.solver_options)
        return result.GetSolution(self.Q), result


def build_whole_path(
    model: ArmModel, path: TaskPath, count: int, q_home: np.ndarray | None = None, options: PathOptions | None = None
) -> WholePathProgram:
    """Build the whole-path ``MathematicalProgram`` over the first ``count`` waypoints (not solved)."""
    return WholePathProgram(model, path, count, q_home, options or PathOptions())


def _clearance_margin(model: ArmModel, options: PathOptions):
    """m(q) = 1 - y(q) >= 0 of Drake's minimum-distance constraint (the constraint formulation's clearance)."""
    d = MinimumDistanceLowerBoundConstraint(
        model.plant, options.min_clearance_m, model.plant_context, influence_distance_offset=options.influence_m
    )
    ub = float(d.upper_bound()[0])

    def margin(q, gradient=False):
        if not gradient:
            return ub - float(d.Eval(np.asarray(q, dtype=float))[0])
        y = d.Eval(InitializeAutoDiff(np.asarray(q, dtype=float)))
        return ub - float(ExtractValue(y).ravel()[0]), -ExtractGradient(y)[0]

    return margin


def solve_whole_path(
    model: ArmModel,
    sequential: PathSolution,
    *,
    options: PathOptions | None = None,
    check: ObstacleCheck | None = None,
) -> PathSolution:
    """Whole-path optimisation over the waypoints ``sequential`` solved, warm-started from its answer.

    The answer is polished and verified waypoint by waypoint (with obstacles:
    the clearance ``options.min_clearance_m`` at each waypoint, and no collision
    between waypoints); if any check fails, or the answer's sum of squared steps
    is not below the sequential one, the sequential answer is kept and
    ``extra['whole_path_kept_sequential']`` says why.  ``extra`` records the
    joint motion saved against the sequential answer.

    Raises:
        InputError: ``options`` hold the tool's orientation or an approach axis,
            which this program does not model (refused, never dropped).
    """
    options = options or PathOptions()
    refuse_held_tool(options, "the whole-path program")
    if sequential.held_tool is not None:
        raise Unsupported(
            "held_tool",
            sequential.held_tool,
            "cannot be combined with the whole-path program: it holds the position only",
        )
    t0 = time.perf_counter()
    path, count = sequential.path, sequential.num_solved
    q_home = sequential.q_home
    has_obs = check is not None and check.has_obstacles
    extra: dict = {"whole_path_solver": options.whole_path_solver}
    q_out = sequential.q.copy()
    if count >= 1:
        Q, status = _run_solver(model, sequential, count, options, extra)
        Q = np.array([polish(model, Q[k], path.waypoints_m[k]) for k in range(count)])
        bad = _waypoint_failures(model, check, options, path, Q, has_obs)
        kept = _kept_sequential_reason(model, check, options, sequential, Q, bad, has_obs, status)
        if kept:
            extra["whole_path_kept_sequential"] = kept
        else:
            q_out = Q
        extra["whole_path_solver_result"] = status
    _record_motion_saved(extra, sequential.q, q_out, q_home)
    return PathSolution(
        method="whole_path",
        path=path,
        q=q_out,
        q_home=q_home,
        solver=options.whole_path_solver,
        formulation="constraint" if has_obs else "none",
        solve_time_s=time.perf_counter() - t0,
        failed_waypoint=sequential.failed_waypoint,
        reason=sequential.reason,
        seed=sequential.seed,
        attempts=[1] * count,
        extra=extra,
        tolerance_m=options.tolerance_m,
        required_clearance_m=options.min_clearance_m if has_obs else 0.0,
        requested_clearance_m=options.min_clearance_m if has_obs else None,
        q_lower=model.arm.q_lower,
        q_upper=model.arm.q_upper,
    )


def _run_solver(model: ArmModel, sequential: PathSolution, count: int, options: PathOptions, extra: dict):
    """The chosen whole-path solver from the sequential answer: ``(Q, status)``; notes go in ``extra``."""
    path, q_home = sequential.path, sequential.q_home
    if options.whole_path_solver == "newton":
        margin = _clearance_margin(model, options) if model.obstacle_geometry_ids else None
        Q, info = newton_whole_path(
            model,
            path.waypoints_m[:count],
            sequential.q,
            q_home,
            margin=margin,
            max_iterations=min(options.whole_path_max_iterations, 100),
        )
        extra["whole_path_iterations"] = info["iterations"]
        if margin is not None:
            extra["whole_path_active_clearance_waypoints"] = info["active"]
        status = "converged" if info["converged"] else "not converged"
    else:
        Q, result = build_whole_path(model, path, count, q_home, options).solve(sequential.q)
        status = result.get_solution_result().name
    return Q, status


def _waypoint_failures(
    model: ArmModel, check, options: PathOptions, path: TaskPath, Q: np.ndarray, has_obs: bool
) -> list[str]:
    """Why each waypoint of ``Q`` fails verification (position, clearance, joint limits)."""
    bad = []
    for k in range(len(Q)):
        ok, _, why = accept_waypoint(model, check, options, "constraint", Q[k], path.waypoints_m[k])
        if ok and has_obs and check.clearance_m(Q[k]) < options.min_clearance_m - 1e-6:
            ok, why = False, f"clearance below {options.min_clearance_m * 1000:g} mm"
        if (
            ok
            and model.arm.has_limits
            and (np.any(Q[k] < model.arm.q_lower - 1e-12) or np.any(Q[k] > model.arm.q_upper + 1e-12))
        ):
            ok, why = False, "outside the joint limits"
        if not ok:
            bad.append(f"waypoint {k}: {why}")
    return bad


def _kept_sequential_reason(
    model: ArmModel,
    check,
    options: PathOptions,
    sequential: PathSolution,
    Q: np.ndarray,
    bad: list[str],
    has_obs: bool,
    status: str,
) -> str | None:
    """Why the sequential answer is kept instead of ``Q`` (a failed check, or more motion); None to take ``Q``."""
    path, q_home = sequential.path, sequential.q_home
    before_sq = joint_motion(sequential.q, q_home)["sum_sq_deg2"]
    after_sq = joint_motion(Q, q_home)["sum_sq_deg2"]
    if not bad and has_obs:  # the waypoints were verified: the samples between them (as verify_path takes them)
        trial = PathSolution(method="whole_path", path=path, q=Q, q_home=q_home, solver="", formulation="")
        least, worst = clearance_between(trial, check, options.sample_resolution_rad)
        if least <= 0:
            bad.append(f"collision between waypoints (segment {worst})")
    if bad:
        return f"{len(bad)} checks failed ({bad[0]}); solver: {status}"
    if after_sq > before_sq:
        return (
            f"its sum of squared steps {after_sq:.4g} deg^2 is above the sequential {before_sq:.4g}; solver: {status}"
        )
    return None


def _record_motion_saved(extra: dict, q_sequential: np.ndarray, q_out: np.ndarray, q_home) -> None:
    """Record in ``extra`` the sequential answer's motion and what the whole-path answer saves."""
    before, after = joint_motion(q_sequential, q_home), joint_motion(q_out, q_home)
    extra["sequential_total_joint_motion_deg"] = before["total_deg"]
    extra["sequential_sum_squared_steps_deg2"] = before["sum_sq_deg2"]
    extra["motion_saved_deg"] = before["total_deg"] - after["total_deg"]
    extra["sum_squared_steps_saved_pct"] = (
        100.0 * (1 - after["sum_sq_deg2"] / before["sum_sq_deg2"]) if before["sum_sq_deg2"] > 0 else 0.0
    )
