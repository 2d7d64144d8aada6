"""Redundancy resolution along task-space paths (paper Sect. 2.3, Eqs. 7-9; Sect. 3.2, 3.3).

At waypoint k the arm moves as little as it can from the previous waypoint:

    minimise  f = sum_j (theta_prev_j - theta_j)^2          (Eq. 7)
    subject to  g = ||E(theta) - P_k||^2 = 0                 (Eq. 8)

``theta_prev`` is the previous waypoint's answer (the home configuration for the
first).  The program is one ``InverseKinematics`` with a position constraint
E(theta) = P_k (Eq. 8 as three equalities, which SQP handles better than the
squared norm) and the quadratic cost of Eq. 7 (beyond the paper: when the path
holds the tool, an ``OrientationConstraint`` and/or ``AngleBetweenVectorsConstraint``
too, at ``held_tool.PROGRAM_MARGIN`` of the tolerances); it is built once per path and
re-targeted per waypoint, then solved by SQP (SNOPT, the paper's Sect. 2.4.3) or
IPOPT, warm-started from ``theta_prev``.

With obstacles two formulations run side by side:

* ``constraint``: a minimum-distance lower bound on exact SceneGraph distances
  (``MinimumDistanceLowerBoundConstraint``), the same as the obstacle work;
* ``penalty``: the paper's Eq. (9), a fixed penalty of 1000 added to f for each
  link point inside an obstacle's bounding box (Sect. 2.2, Table 2).

The baseline "no redundancy resolution" is the paper's: plain IK (Eq. 5, by
Nelder-Mead as in Sect. 2.4.1) at each waypoint from a fresh, seeded random
start.  Beyond the paper, ``whole_path.solve_whole_path`` optimises all
waypoints at once (sum_k ||q_{k+1} - q_k||^2 under every waypoint's
constraints), warm-started from the sequential answer, and ``verify_path``
samples the joint-space segments between waypoints for exact clearance and for
the end-effector's deviation from the task path.

SI units inside (m, rad); ``PathSolution.to_json`` reports mm and degrees.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.math import RotationMatrix
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._solve import polish, random_configurations
from drake_hyperik.paths._baseline import free_start
from drake_hyperik.paths._check import (
    ObstacleCheck,
    accept_waypoint,
    move_is_clear,
    move_keeps_tool,
    required_clearance_m,
    unreachable_reason,
    within_limits,
)
from drake_hyperik.paths._held_tool import PROGRAM_MARGIN
from drake_hyperik.paths._options import PathOptions, make_path_solver
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.paths._tasks import TaskPath
from drake_hyperik.paths._waypoint_newton import WaypointNewton
from drake_hyperik.units import MM


class RedundancyProgram:
    """Eqs. (7)-(8) (or (9)) for one arm model, built once and re-targeted per waypoint.

    Build it with ``build_redundancy``.  ``prog`` is the ``MathematicalProgram``,
    ``q`` its decision variables, ``position_binding`` the position equality
    E(q) = P (Eq. 8), ``cost_binding`` the cost sum_j (q_prev_j - q_j)^2 (Eq. 7),
    ``distance_binding`` the minimum-distance constraint (constraint formulation
    with obstacles) and ``penalty_binding`` the Eq. (9) penalty (penalty
    formulation with obstacles).  When ``options.held_tool`` is set,
    ``orientation_binding`` bounds angle(R_WT, R_WE) and ``approach_binding`` the
    angle between the tool axis and the approach axis (each at ``PROGRAM_MARGIN``
    of its tolerance), and the waypoint Newton steps (position only) are off.
    """

    def __init__(self, model: ArmModel, options: PathOptions, check: ObstacleCheck | None = None):
        self.model = model
        self.options = options
        self.check = check
        plant = model.plant
        self.ik = InverseKinematics(plant, model.plant_context, with_joint_limits=model.arm.has_limits)
        self.prog = self.ik.get_mutable_prog()
        self.q = self.ik.q()
        n = plant.num_positions()
        zero = np.zeros(3)
        self.position_binding = self.ik.AddPositionConstraint(model.tip, zero, plant.world_frame(), zero, zero)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        self.cost_binding = self.prog.AddQuadraticErrorCost(np.eye(n), np.zeros(n), self.q)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        self.distance_binding = None
        self.penalty_binding = None
        own = check is not None and check.self_collision
        if options.formulation == "constraint" and (model.obstacle_geometry_ids or own):
            self.distance_binding = self.ik.AddMinimumDistanceLowerBoundConstraint(
                options.min_clearance_m, options.influence_m
            )
        if options.formulation == "penalty" and check is not None and check.has_obstacles:
            self.penalty_binding = self.prog.AddCost(self._penalty, self.q)
        self.held = options.held_tool
        self.orientation_binding = self.approach_binding = None
        if self.held is not None:
            self._add_held_tool(model, self.held)
        self.solver, self.solver_options = make_path_solver(options.solver)
        # Eqs. (7)-(8) by Newton steps before SQP (see paths.waypoint_newton); they solve the
        # position only, so a held tool goes straight to SQP.
        self.newton = WaypointNewton(model.arm) if self.held is None else None
        self.target_m = np.zeros(3)
        self.q_prev = np.zeros(n)

    def _add_held_tool(self, model, held):
        world = model.plant.world_frame()
        if held.orientation_rpy_rad is not None:
            self.orientation_binding = self.ik.AddOrientationConstraint(
                world, held.R_WT, model.tip, RotationMatrix(), PROGRAM_MARGIN * held.orientation_tolerance_rad
            )
        if held.approach_axis is not None:
            self.approach_binding = self.ik.AddAngleBetweenVectorsConstraint(
                world,
                np.asarray(held.approach_axis, dtype=float),
                model.tip,
                model.arm.tool_axis,
                0.0,
                PROGRAM_MARGIN * held.approach_angle_rad,
            )

    def _penalty(self, q):
        """Eq. (9): ``penalty`` per link point in a bounding box (piecewise constant)."""
        if q.dtype == object:
            value = np.array([x.value() for x in q])
            count = int(self.check.colliding_points(value))
            # Zero derivative: the paper's penalty is flat between jumps.
            return AutoDiffXd(self.options.point_penalty * count, np.zeros(q[0].derivatives().size))
        return self.options.point_penalty * float(self.check.colliding_points(q))

    def set_waypoint(self, p_W: np.ndarray, q_prev: np.ndarray) -> None:
        """Re-target to waypoint P (Eq. 8) and the cost to ``q_prev`` (Eq. 7)."""
        self.target_m = np.asarray(p_W, dtype=float)
        self.q_prev = np.asarray(q_prev, dtype=float)
        self.position_binding.evaluator().set_bounds(self.target_m, self.target_m)  # type: ignore[attr-defined]  # this binding's evaluator has bounds
        n = len(self.q_prev)
        self.cost_binding.evaluator().UpdateCoefficients(
            2 * np.eye(n),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            -2 * self.q_prev,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            float(self.q_prev @ self.q_prev),
        )

    def solve_once(self, q_start: np.ndarray) -> tuple[np.ndarray, object]:
        """One local solve from ``q_start``: ``(q, MathematicalProgramResult)``."""
        result = self.solver.Solve(self.prog, np.asarray(q_start, dtype=float), self.solver_options)
        return result.GetSolution(self.q), result


def build_redundancy(
    model: ArmModel, options: PathOptions | None = None, check: ObstacleCheck | None = None
) -> RedundancyProgram:
    """Build the per-waypoint redundancy-resolution program (not yet targeted or solved)."""
    return RedundancyProgram(model, options or PathOptions(), check)


def solve_path(
    model: ArmModel,
    path: TaskPath,
    *,
    q_home: np.ndarray | None = None,
    options: PathOptions | None = None,
    check: ObstacleCheck | None = None,
    seed: int = 0,
    program: RedundancyProgram | None = None,
) -> PathSolution:
    """Redundancy resolution along ``path``, waypoint after waypoint (Eqs. 7-8, or 9).

    Each waypoint minimises the joint rotation from the previous answer (from
    ``q_home`` for the first) under the position equality, warm-started from the
    previous answer, then is polished and verified (Drake FK; exact clearance or
    the point test with obstacles).  A waypoint whose warm start fails is
    retried from ``options.retries`` seeded random starts, keeping the verified
    answer of least cost.  Without ``q_home`` the first waypoint is plain IK
    from a seeded random start (with a held tool: this program from the
    arm's default configuration, then from seeded random starts).  With a held
    tool (``options.held_tool``) every answer keeps it, by Drake FK, at the
    waypoint and on the move from the previous one.  The first waypoint that still fails ends the
    solve: the solved part is kept and ``failed_waypoint``/``reason`` say why.

    Args:
        model: The arm model (with its obstacles).
        path: The task path.
        q_home: Home configuration (rad), or None.
        options: Settings.
        check: Collision tests of the scene (None: no obstacles).
        seed: Seed of the random starts (recorded).
        program: A program from ``build_redundancy`` to reuse.

    Returns:
        The ``PathSolution`` (not yet through ``verify_path``'s segment checks).
    """
    options = options or PathOptions()
    t0 = time.perf_counter()
    has_obs = check is not None and check.has_obstacles
    formulation = options.formulation if has_obs else "none"
    prog = program or build_redundancy(model, options, check)
    rng = np.random.default_rng(seed)
    q_prev = None if q_home is None else np.asarray(q_home, dtype=float)
    qs, attempts, failed, reason = _solve_waypoints(model, prog, path, q_prev, options, check, formulation, rng, seed)
    n = model.num_positions
    return PathSolution(
        method="redundancy" if formulation != "penalty" else "penalty",
        path=path,
        q=np.asarray(qs, dtype=float).reshape(-1, n),
        q_home=None if q_home is None else np.asarray(q_home, dtype=float),
        solver=options.solver,
        formulation=formulation,
        solve_time_s=time.perf_counter() - t0,
        failed_waypoint=failed,
        reason=reason,
        seed=seed,
        attempts=attempts,
        tolerance_m=options.tolerance_m,
        required_clearance_m=required_clearance_m(options, formulation) if has_obs else 0.0,
        requested_clearance_m=options.min_clearance_m if has_obs else None,
        q_lower=model.arm.q_lower,
        q_upper=model.arm.q_upper,
        held_tool=options.held_tool,
    )


def _solve_waypoints(model, prog, path, q_prev, options, check, formulation, rng, seed):
    """Waypoint after waypoint until one fails: ``(qs, attempts, failed waypoint, reason)``."""
    qs, attempts = [], []
    failed, reason = None, ""
    for k, p in enumerate(path.waypoints_m):
        if q_prev is None and prog.held is not None:
            q, n_try, why = _free_start_held(model, prog, p, options, check, formulation, rng)
        elif q_prev is None:
            q, n_try, why = free_start(model, p, options, check, formulation, seed)
        else:
            q, n_try, why = _solve_waypoint(model, prog, p, q_prev, options, check, formulation, rng)
        attempts.append(n_try)
        if q is None:
            failed = k
            reason = f"waypoint {k} at {np.round(p / MM, 3).tolist()} mm: {why}"
            break
        qs.append(q)
        q_prev = q
    return qs, attempts, failed, reason


def _free_start_held(model, prog, p, options, check, formulation, rng):
    """First waypoint without a home and with a held tool: ``(q or None, attempts, why-not)``.

    The program (its cost pulls toward the start itself) from the arm's default
    configuration, then from ``options.retries`` seeded uniform starts; the first
    answer that verifies (``accept_waypoint``: position, limits, clearance, tool) wins.
    """
    starts = [model.arm.clip(model.arm.q_default)] + list(random_configurations(model.arm, rng, options.retries))
    first_why = ""
    for i, start in enumerate(starts, 1):
        prog.set_waypoint(p, start)
        q = polish(model, prog.solve_once(start)[0], p)
        ok, _, why = accept_waypoint(model, check, options, formulation, q, p)
        if ok:
            return q, i, ""
        first_why = first_why or why
    return (
        None,
        len(starts),
        unreachable_reason(model, p) or (f"no verified solution from {len(starts)} starts ({first_why})"),
    )


def _restart_points(model, q_prev, rng, count):
    """Restarts of a failed waypoint: perturbations of q_prev of growing size, then uniform."""
    scales = [0.05, 0.1, 0.2, 0.4, 0.8]
    out = [q_prev + rng.normal(0.0, s, q_prev.shape) for s in scales[:count]]
    if count > len(out):
        out.extend(random_configurations(model.arm, rng, count - len(out)))
    lo, hi = model.arm.q_lower, model.arm.q_upper
    return [np.clip(x, lo, hi) for x in out]


def _solve_waypoint(model, prog, p, q_prev, options, check, formulation, rng):
    """One waypoint of ``solve_path``: ``(q or None, attempts, why-not)``.

    The warm start from ``q_prev`` is tried first; if its answer does not
    verify, restarts (``_restart_points``) run until three verified answers are
    found, and the one of least Eq. (7) cost is kept.  In the constraint
    formulation an answer verifies only if the joint-space move to it from
    ``q_prev`` is collision-free too (sampled as ``verify_path`` does), so a
    restart cannot jump through an obstacle.  In the penalty formulation
    an answer verifies when it reaches P; the kept one has the least Eq. (9)
    value, so a collision-free answer wins when one is found (collisions that
    remain are reported, as the formulation allows them).
    """
    prog.set_waypoint(p, q_prev)
    penalty = formulation == "penalty"
    retries = min(options.retries, options.penalty_retries) if penalty else options.retries
    if unreachable_reason(model, p):
        retries = 0  # out of reach: no restart can help
    found = []
    first_why = ""
    if prog.newton is not None and not penalty:
        q = _newton_answer(model, prog, p, q_prev, options, check, formulation)
        if q is not None:
            return q, 1, ""
    starts = [q_prev]  # restarts are drawn only if the warm start fails
    i = 0
    while i < len(starts):
        start = starts[i]
        i += 1
        q, _ = prog.solve_once(start)
        q = polish(model, q, p)
        ok, why, count = _verify_answer(model, p, q_prev, q, options, check, formulation)
        if i == 1 and retries and (not ok or count > 0):
            starts.extend(_restart_points(model, q_prev, rng, retries))
        if not ok:
            first_why = first_why or why
            continue
        if not model.arm.has_limits:
            q = q_prev + wrap_angle(q - q_prev)  # the same configuration, reached the shorter way round
        cost = float(np.sum((q - q_prev) ** 2)) + options.point_penalty * count
        found.append((cost, i, q))
        if penalty and count == 0:
            break
        if not penalty and (i == 1 or len(found) >= 3):
            break
    attempts = i
    if found:
        return min(found, key=lambda c: (c[0], c[1]))[2], attempts, ""
    return None, attempts, _failure_reason(model, p, first_why, attempts)


def _newton_answer(model, prog, p, q_prev, options, check, formulation):
    """The Newton answer of Eqs. (7)-(8) at ``p`` if it verifies, else None."""
    # Newton steps on the KKT system first: its answer, verified as an SQP answer is
    # (with obstacles: the exact clearance and a clear move), is the warm start's optimum.
    q, _ = prog.newton.solve(p, q_prev)
    if q is not None:
        ok, _, why = accept_waypoint(model, check, options, formulation, q, p)
        if ok and check is not None and check.has_obstacles:
            ok, why = move_is_clear(check, q_prev, q, options.sample_resolution_rad)
        if ok:
            return q
    return None


def _verify_answer(model, p, q_prev, q, options, check, formulation):
    """Verify one local answer at ``p``: ``(ok, why-not, link points in boxes (penalty only))``."""
    if formulation == "penalty":
        err = model.position_error_m(q, p)
        ok = bool(np.all(np.isfinite(q))) and err <= options.tolerance_m and within_limits(model.arm, q)
        why = f"position error {err / MM:.3g} mm" if err > options.tolerance_m else "outside the joint limits"
        count = int(check.colliding_points(q)) if ok else 0
    else:
        ok, _, why = accept_waypoint(model, check, options, formulation, q, p)
        count = 0
        if ok and check is not None and check.has_obstacles:
            ok, why = move_is_clear(check, q_prev, q, options.sample_resolution_rad)
        if ok and options.held_tool is not None:
            ok, why = move_keeps_tool(model, options.held_tool, q_prev, q, options.sample_resolution_rad)
    return ok, why, count


def _failure_reason(model, p, first_why, attempts):
    """Why no answer verified at ``p``: out of reach, or what the warm start and restarts hit."""
    unreachable = unreachable_reason(model, p)
    if unreachable:
        return unreachable
    return f"no verified solution from the warm start ({first_why}) nor from {attempts - 1} restarts"
