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
each waypoint's sum_i lambda_i d^2 E_i / dq^2 by central differences of the D-H
Jacobian), each waypoint's linearised constraint is eliminated in its null space,
and the reduced system, block tridiagonal in the waypoints, is solved by block
Cholesky in O(N); an l1 merit line search with a second-order correction
globalises it.  Without obstacles it converges quadratically in about five
iterations (~0.1 s for 100 waypoints).  With obstacles, the clearance is the
margin m = 1 - y >= 0 of Drake's ``MinimumDistanceLowerBoundConstraint`` (y <= 1),
handled by an active set (waypoints on the boundary carry dm/dq as one more
row); convergence there is slower (tens of iterations, capped at 100, and
reported).  Joint limits are not modelled: an answer outside them is rejected.

Every answer is polished with Drake's Jacobian and verified with Drake FK and
exact distances (at and between waypoints) before it replaces the sequential
one; otherwise the sequential answer stays and ``extra`` says why.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pydrake.autodiffutils import ExtractGradient, ExtractValue, InitializeAutoDiff
from pydrake.multibody.inverse_kinematics import (
    MinimumDistanceLowerBoundConstraint,
    PositionConstraint,
)
from pydrake.solvers import MathematicalProgram

from drake_hyperik.arm.kinematics import ArmSpec, ee_jacobian
from drake_hyperik.arm.plant import ArmModel
from drake_hyperik.ik.solve import polish
from drake_hyperik.paths.check import ObstacleCheck, accept_waypoint
from drake_hyperik.paths.options import PathOptions, make_path_solver
from drake_hyperik.paths.solution import PathSolution, joint_motion
from drake_hyperik.paths.tasks import TaskPath
from drake_hyperik.paths.verify import verify_path

__all__ = ["WholePathProgram", "build_whole_path", "newton_whole_path", "solve_whole_path"]


class WholePathProgram:
    """All waypoints in one ``MathematicalProgram`` (for IPOPT or SNOPT).

    ``Q`` holds the decision variables, one row per waypoint; each row carries
    its waypoint's position equality (Eq. 8), the joint limits, and with
    obstacles the minimum-distance lower bound.
    """

    def __init__(self, model: ArmModel, path: TaskPath, count: int, q_home: np.ndarray | None,
                 options: PathOptions):
        plant, ctx = model.plant, model.plant_context
        n = plant.num_positions()
        self.model, self.options = model, options
        self.prog = MathematicalProgram()
        self.Q = self.prog.NewContinuousVariables(count, n, "q")
        step = np.block([[np.eye(n), -np.eye(n)], [-np.eye(n), np.eye(n)]]) * 2
        for k in range(count - 1):
            self.prog.AddQuadraticCost(step, np.zeros(2 * n), np.concatenate([self.Q[k], self.Q[k + 1]]),
                                       is_convex=True)
        if q_home is not None:
            self.prog.AddQuadraticErrorCost(np.eye(n), np.asarray(q_home, dtype=float), self.Q[0])
        world = plant.world_frame()
        self.position_bindings = []
        for k in range(count):
            p = path.waypoints_m[k]
            c = PositionConstraint(plant, world, p, p, model.ee, np.zeros(3), ctx)
            self.position_bindings.append(self.prog.AddConstraint(c, self.Q[k]))
            if model.arm.has_limits:
                self.prog.AddBoundingBoxConstraint(model.arm.q_lower, model.arm.q_upper, self.Q[k])
            if model.obstacle_geometry_ids:
                d = MinimumDistanceLowerBoundConstraint(plant, options.min_clearance_m, ctx,
                                                        influence_distance_offset=options.influence_m)
                self.prog.AddConstraint(d, self.Q[k])
        solver = options.whole_path_solver if options.whole_path_solver != "newton" else "ipopt"
        self.solver, self.solver_options = make_path_solver(solver, options.whole_path_max_iterations)

    def solve(self, q_init: np.ndarray):
        """Solve from the configurations ``q_init`` ``(count, n)``: ``(Q, result)``."""
        result = self.solver.Solve(self.prog, np.asarray(q_init, dtype=float).ravel(), self.solver_options)
        return result.GetSolution(self.Q), result


def build_whole_path(model: ArmModel, path: TaskPath, count: int, q_home: np.ndarray | None = None,
                     options: PathOptions | None = None) -> WholePathProgram:
    """Build the whole-path ``MathematicalProgram`` over the first ``count`` waypoints (not solved)."""
    return WholePathProgram(model, path, count, q_home, options or PathOptions())


def _cost(Q: np.ndarray, q_home: np.ndarray | None) -> float:
    d = np.diff(Q, axis=0)
    f = float(np.sum(d * d))
    if q_home is not None:
        f += float(np.sum((Q[0] - q_home) ** 2))
    return f


def _cost_gradient(Q: np.ndarray, q_home: np.ndarray | None) -> np.ndarray:
    g = np.zeros_like(Q)
    d = np.diff(Q, axis=0)
    g[1:] += 2 * d
    g[:-1] -= 2 * d
    if q_home is not None:
        g[0] += 2 * (Q[0] - q_home)
    return g


def _constraint_hessians(arm: ArmSpec, Q: np.ndarray, lam: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """sum_i lambda_ki d^2 E_i(q_k) / dq^2 per waypoint, by central differences of the D-H Jacobian."""
    n = Q.shape[1]
    E = np.eye(n) * eps
    _, Jp = ee_jacobian(arm, Q[:, None, :] + E[None])  # (N, n, 3, n)
    _, Jm = ee_jacobian(arm, Q[:, None, :] - E[None])
    H = np.einsum("kjiq,ki->kjq", Jp - Jm, lam) / (2 * eps)
    return 0.5 * (H + np.transpose(H, (0, 2, 1)))


def _block_tridiagonal_solve(D: list[np.ndarray], B: list[np.ndarray], r: list[np.ndarray]):
    """Solve the SPD block-tridiagonal system (diagonal D_k, super-diagonal B_k) by block Cholesky.

    Raises ``np.linalg.LinAlgError`` when a pivot block is not positive definite.
    """
    N = len(D)
    chol, z = [], []
    for k in range(N):
        M = D[k]
        rk = r[k]
        if k:
            C = B[k - 1]  # M_{k-1,k}
            X = np.linalg.solve(chol[k - 1], C)  # L_{k-1}^{-1} C
            M = M - X.T @ X
            rk = rk - X.T @ z[k - 1]
        L = np.linalg.cholesky(M)
        chol.append(L)
        z.append(np.linalg.solve(L, rk))
    y = [None] * N
    for k in range(N - 1, -1, -1):
        rhs = z[k]
        if k < N - 1:
            rhs = rhs - np.linalg.solve(chol[k], B[k]) @ y[k + 1]
        y[k] = np.linalg.solve(chol[k].T, rhs)
    return y


def newton_whole_path(arm: ArmSpec, waypoints_m: np.ndarray, Q0: np.ndarray, q_home: np.ndarray | None = None,
                      *, margin=None, max_iterations: int = 50,
                      tolerance_rad: float = 1e-11) -> tuple[np.ndarray, dict]:
    """Newton's method on the whole-path KKT conditions.

    Per iteration, with c_k = E(q_k) - P_k and J_k = dE/dq at q_k (D-H model):
    the step dq_k = -J_k^+ c_k + Z_k y_k keeps each waypoint's linearised
    constraint (Z_k its Jacobian's null space), and y solves the reduced Newton
    system Z^T W Z y = -Z^T (g + W dq_p), W the exact Hessian of the Lagrangian
    (block tridiagonal); multipliers come from least squares on W dq + g + J^T
    lambda = 0.  A pivot that is not positive definite adds damping.  The step
    (or the step followed by a second-order correction back onto the waypoints)
    is cut back until the merit f + mu sum_k ||c_k||_1 decreases.

    Inequalities m(q_k) >= 0 (``margin``: the obstacle clearance) are handled by
    an active set: a waypoint whose margin is (numerically) zero carries the row
    dm/dq as one more equality; it leaves the set when its multiplier has the
    wrong sign, and a step that would make an inactive margin negative is not
    taken -- that waypoint joins the set and the step is recomputed.  (Their
    curvature enters W by central differences of their gradients.)

    Args:
        arm: The arm.
        waypoints_m: The waypoints P_k, shape ``(N, 3)``.
        Q0: Start configurations, shape ``(N, n)`` (the sequential answer,
            which must satisfy every margin).
        q_home: Home configuration (cost term ||q_0 - q_home||^2), or None.
        margin: Optional ``margin(q, gradient) -> m`` or ``(m, dm/dq)``.
        max_iterations: Iteration cap.
        tolerance_rad: Stop when the largest joint step is below this.

    Returns:
        ``(Q, info)``; ``info`` has ``iterations``, ``converged``, ``cost`` and
        ``active`` (waypoints on their margin's boundary).
    """
    P = np.asarray(waypoints_m, dtype=float)
    Q = np.array(Q0, dtype=float)
    N, n = Q.shape
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    diag = np.full(N, 4.0)
    diag[0] = 2.0 + (2.0 if home is not None else 0.0)
    diag[-1] = 2.0 if N > 1 else diag[-1]
    if N == 1:
        diag[0] = 2.0 if home is not None else 0.0

    def residual(Qx):
        p, J = ee_jacobian(arm, Qx)
        return p - P, J

    def margins(Qx):
        return np.array([margin(q, False) for q in Qx]) if margin is not None else np.zeros(N)

    active = set(np.flatnonzero(margins(Q) <= 1e-4).tolist()) if margin is not None else set()
    c, J = residual(Q)
    g = _cost_gradient(Q, home)
    lam = np.array([-np.linalg.lstsq(J[k].T, g[k], rcond=None)[0] for k in range(N)])
    converged, it, replans = False, 0, 0
    nu: dict[int, float] = {}  # multipliers of the active margins
    while it < max_iterations:
        it += 1
        c, J = residual(Q)
        g = _cost_gradient(Q, home)
        Hc = _constraint_hessians(arm, Q, lam)
        Wd = [diag[k] * np.eye(n) + Hc[k] for k in range(N)]  # W's diagonal blocks; off-diagonal -2 I
        A, ce = list(J), list(c)
        for k in active:
            m_k, dm_k = margin(Q[k], True)
            A[k] = np.vstack([J[k], dm_k[None]])
            ce[k] = np.append(c[k], m_k)
            if nu.get(k, 0.0) != 0.0:  # the margin's curvature, by central differences of its gradient
                eps = 1e-4  # distance gradients are GJK-accurate to ~1e-6: a wider stencil
                Hm = np.array([(margin(Q[k] + eps * e, True)[1] - margin(Q[k] - eps * e, True)[1]) / (2 * eps)
                               for e in np.eye(n)])
                Wd[k] = Wd[k] + nu[k] * 0.5 * (Hm + Hm.T)
        Z, dqp = [], []
        for k in range(N):
            U, S, Vt = np.linalg.svd(A[k])
            rank = len(ce[k])
            Z.append(Vt[rank:].T)
            dqp.append(-Vt[:rank].T @ ((U.T @ ce[k]) / S))
        dqp = np.array(dqp)
        Wdqp = np.array([Wd[k] @ dqp[k] for k in range(N)])
        Wdqp[1:] -= 2 * dqp[:-1]
        Wdqp[:-1] -= 2 * dqp[1:]
        r = [-Z[k].T @ (g[k] + Wdqp[k]) for k in range(N)]
        B = [-2 * Z[k].T @ Z[k + 1] for k in range(N - 1)]
        damping = 0.0
        while True:
            D = [Z[k].T @ Wd[k] @ Z[k] + damping * np.eye(Z[k].shape[1]) for k in range(N)]
            try:
                y = _block_tridiagonal_solve(D, B, r)
                break
            except np.linalg.LinAlgError:
                damping = 1e-6 if damping == 0.0 else damping * 10
                if damping > 1e6:
                    return Q, {"iterations": it, "converged": False, "cost": _cost(Q, home), "active": sorted(active)}
        dq = dqp + np.array([Z[k] @ y[k] for k in range(N)])
        Wdq = np.array([Wd[k] @ dq[k] for k in range(N)])
        Wdq[1:] -= 2 * dq[:-1]
        Wdq[:-1] -= 2 * dq[1:]
        lam_ext = [-np.linalg.lstsq(A[k].T, g[k] + Wdq[k], rcond=None)[0] for k in range(N)]
        lam_new = np.array([v[:3] for v in lam_ext])
        # For m >= 0 the multiplier of the row dm/dq must be <= 0 (it pushes away from the obstacle).
        release = {k for k in active if lam_ext[k][3] > 1e-12}
        nu_new = {k: float(lam_ext[k][3]) for k in active}
        mu = 2.0 * float(max(np.abs(v).max() for v in lam_ext)) + 1e-9

        def merit(Qx):
            f = _cost(Qx, home) + mu * float(np.abs(residual(Qx)[0]).sum())
            if active:
                f += mu * float(sum(abs(margin(Qx[k], False)) for k in active))
            return f

        def corrected(Qx):
            # Second-order correction: one minimum-norm Gauss-Newton step back onto
            # every waypoint and active margin (avoids the Maratos effect that
            # stalls l1-merit steps).
            cx, Jx = residual(Qx)
            out = Qx - np.einsum("kqi,ki->kq", np.linalg.pinv(Jx), cx)
            for k in active:
                m_k, dm_k = margin(Qx[k], True)
                Ak = np.vstack([Jx[k], dm_k[None]])
                out[k] = Qx[k] - np.linalg.pinv(Ak) @ np.append(cx[k], m_k)
            return out

        m0 = merit(Q)
        alpha, accepted, blocking = 1.0, None, set()
        while alpha > 1e-8:
            for trial in (Q + alpha * dq, corrected(Q + alpha * dq)):
                if merit(trial) > m0 + 1e-15:
                    continue
                if margin is not None:
                    mt = margins(trial)
                    blocked = {k for k in range(N) if k not in active and mt[k] < 0}
                    if blocked:
                        blocking |= blocked
                        continue
                accepted = trial
                break
            if accepted is not None or blocking:
                break
            alpha *= 0.5
        if accepted is None and blocking and replans < 10 * N:
            active |= blocking  # the step ran into these margins: keep them on the boundary
            replans += 1
            it -= 1
            continue
        if accepted is None:
            break  # no descent: the start is already (numerically) stationary
        step = float(np.abs(accepted - Q).max())
        Q = accepted
        lam = lam + alpha * (lam_new - lam)
        nu = {k: nu.get(k, 0.0) + alpha * (v - nu.get(k, 0.0)) for k, v in nu_new.items() if k not in release}
        active -= release
        if step < tolerance_rad and not release:
            converged = True
            break
    return Q, {"iterations": it, "converged": converged, "cost": _cost(Q, home), "active": sorted(active)}


def _clearance_margin(model: ArmModel, options: PathOptions):
    """m(q) = 1 - y(q) >= 0 of Drake's minimum-distance constraint (the constraint formulation's clearance)."""
    d = MinimumDistanceLowerBoundConstraint(model.plant, options.min_clearance_m, model.plant_context,
                                            influence_distance_offset=options.influence_m)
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
    """
    options = options or PathOptions()
    t0 = time.perf_counter()
    path, count = sequential.path, sequential.num_solved
    q_home = sequential.q_home
    has_obs = check is not None and check.has_obstacles
    extra: dict = {"whole_path_solver": options.whole_path_solver}
    q_out = sequential.q.copy()
    if count >= 1:
        if options.whole_path_solver == "newton":
            margin = _clearance_margin(model, options) if model.obstacle_geometry_ids else None
            Q, info = newton_whole_path(model.arm, path.waypoints_m[:count], sequential.q, q_home, margin=margin,
                                        max_iterations=min(options.whole_path_max_iterations, 100))
            extra["whole_path_iterations"] = info["iterations"]
            if margin is not None:
                extra["whole_path_active_clearance_waypoints"] = info["active"]
            status = "converged" if info["converged"] else "not converged"
        else:
            Q, result = build_whole_path(model, path, count, q_home, options).solve(sequential.q)
            status = result.get_solution_result().name
        Q = np.array([polish(model, Q[k], path.waypoints_m[k]) for k in range(count)])
        bad = []
        for k in range(count):
            ok, _, why = accept_waypoint(model, check, options, "constraint", Q[k], path.waypoints_m[k])
            if ok and has_obs and check.clearance_m(Q[k]) < options.min_clearance_m - 1e-6:
                ok, why = False, f"clearance below {options.min_clearance_m * 1000:g} mm"
            if ok and model.arm.has_limits and (np.any(Q[k] < model.arm.q_lower - 1e-12)
                                                or np.any(Q[k] > model.arm.q_upper + 1e-12)):
                ok, why = False, "outside the joint limits (the Newton solver does not model them)"
            if not ok:
                bad.append(f"waypoint {k}: {why}")
        before_sq = joint_motion(sequential.q, q_home)["sum_sq_deg2"]
        after_sq = joint_motion(Q, q_home)["sum_sq_deg2"]
        if not bad and has_obs:
            trial = PathSolution(method="whole_path", path=path, q=Q, q_home=q_home, solver="", formulation="")
            verify_path(model, trial, check=check, resolution_rad=options.sample_resolution_rad)
            if trial.between.get("min_clearance_m", math.inf) <= 0:
                bad.append(f"collision between waypoints (segment {trial.between['worst_clearance_segment']})")
        if bad:
            extra["whole_path_kept_sequential"] = f"{len(bad)} checks failed ({bad[0]}); solver: {status}"
        elif after_sq > before_sq:
            extra["whole_path_kept_sequential"] = (
                f"its sum of squared steps {after_sq:.4g} deg^2 is above the sequential {before_sq:.4g}; "
                f"solver: {status}"
            )
        else:
            q_out = Q
        extra["whole_path_solver_result"] = status
    before, after = joint_motion(sequential.q, q_home), joint_motion(q_out, q_home)
    extra["sequential_total_joint_motion_deg"] = before["total_deg"]
    extra["sequential_sum_squared_steps_deg2"] = before["sum_sq_deg2"]
    extra["motion_saved_deg"] = before["total_deg"] - after["total_deg"]
    extra["sum_squared_steps_saved_pct"] = (
        100.0 * (1 - after["sum_sq_deg2"] / before["sum_sq_deg2"]) if before["sum_sq_deg2"] > 0 else 0.0
    )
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
