"""The paper's "no redundancy resolution": plain IK (Eq. 5) per waypoint from a fresh start."""

from __future__ import annotations

import time

import numpy as np

from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.paths._check import (
    ObstacleCheck,
    accept_waypoint,
    required_clearance_m,
)
from drake_hyperik.paths._options import PathOptions, refuse_held_tool
from drake_hyperik.paths._solution import PathSolution, failure_reason
from drake_hyperik.paths._tasks import TaskPath
from drake_hyperik.units import MM


def free_start(model, p, options, check, formulation, seed):
    """First waypoint without a home configuration: plain IK, verified."""
    ik_options = IkOptions(
        solver=options.solver,
        tolerance_m=options.tolerance_m,
        history=False,
        time_budget_s=options.baseline_time_budget_s,
    )
    accept = None
    if check is not None and check.has_obstacles:

        def accept(q):
            ok, _, _ = accept_waypoint(model, check, options, formulation, q, p)
            return ok, {}

    r = solve_ik(model, p, options=ik_options, seed=seed, accept=accept)
    if r.success:
        return r.q, r.attempts, ""
    return None, r.attempts, failure_reason(r)


def solve_path_baseline(
    model: ArmModel,
    path: TaskPath,
    *,
    q_home: np.ndarray | None = None,
    options: PathOptions | None = None,
    check: ObstacleCheck | None = None,
    seed: int = 0,
) -> PathSolution:
    """The paper's "no redundancy resolution": plain IK (Eq. 5) per waypoint from a fresh start.

    Waypoint k is solved by ``solve_ik`` from a random start seeded with
    ``seed + k`` (with obstacles, colliding answers are rejected and the solve
    restarts), and its answer is wrapped to (-180, 180] deg (the same
    configuration, since the joints turn freely).  The first failure ends the
    solve, as in ``solve_path``.

    Raises:
        InputError: ``options`` hold the tool's orientation or an approach axis
            (plain IK holds the position only: refused, never dropped).
    """
    options = options or PathOptions()
    refuse_held_tool(options, "the baseline (plain IK, Eq. 5)")
    t0 = time.perf_counter()
    has_obs = check is not None and check.has_obstacles
    ik_options = IkOptions(
        solver=options.baseline_solver,
        tolerance_m=options.tolerance_m,
        history=False,
        time_budget_s=options.baseline_time_budget_s,
    )
    program = build_ik(model, ik_options)
    qs, attempts, failed, reason = [], [], None, ""
    for k, p in enumerate(path.waypoints_m):
        accept = None
        if has_obs:

            def accept(q, p=p):
                ok, _, _ = accept_waypoint(model, check, options, "collision-check", q, p)
                return ok, {}

        r = solve_ik(model, p, options=ik_options, seed=seed + k, program=program, accept=accept)
        attempts.append(r.attempts)
        if not r.success:
            failed = k
            reason = f"waypoint {k} at {np.round(p / MM, 3).tolist()} mm: {failure_reason(r)}"
            break
        q = r.q if model.arm.has_limits else wrap_angle(r.q)
        qs.append(q)
    return PathSolution(
        method="baseline",
        path=path,
        q=np.asarray(qs, dtype=float).reshape(-1, model.num_positions),
        q_home=None if q_home is None else np.asarray(q_home, dtype=float),
        solver=options.baseline_solver,
        formulation="collision-check" if has_obs else "none",
        solve_time_s=time.perf_counter() - t0,
        failed_waypoint=failed,
        reason=reason,
        seed=seed,
        attempts=attempts,
        tolerance_m=options.tolerance_m,
        required_clearance_m=required_clearance_m(options, "collision-check") if has_obs else 0.0,
        requested_clearance_m=options.min_clearance_m if has_obs else None,
        q_lower=model.arm.q_lower,
        q_upper=model.arm.q_upper,
    )
