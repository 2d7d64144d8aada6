"""One grid point of a reachability map, solved and verified (the workers' side).

Per point p:

1. outside the reach ball about the shoulder: ``unreachable``, no solve;
2. the scenario's cluttered solve (``ik._clutter``: the constraint
   formulation, or the paper's penalty method when ``solver.name`` is
   ``nelder-mead``), capped by attempts, not by wall time; a target inside a
   solid (or its clearance) is ``infeasible``;
3. with ``starts`` > 0, a small multi-start (``ik._multistart``, SNOPT local
   solves scored by Eq. (6), each answer checked by exact distances) for more
   distinct collision-free solutions;
4. every candidate is verified again here, independently: the position by
   Drake forward kinematics (error <= the scenario's tolerance) and exact
   SceneGraph distances to the true shapes (>= 0);
5. when nothing verified was found, an obstacle-free IK decides whether p is
   ``reachable`` at all (``blocked``) or not (``not_solved``).

The models are built once per worker process and scenario (a module-level
cache keyed by the scenario's path, text hash and settings); tasks carry only
the scenario's text and numbers.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pyarrow as pa

from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._acceptance import Task, accept
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._multistart import joint_distance, multistart
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.reach._grid import Grid, ReachSettings, ScenarioSource, point_seeds
from drake_hyperik.scenario._options import clutter_options, multistart_options
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.units import M_TO_MM, mm_to_m

STATUSES = {
    "solved": "a verified collision-free solution",
    "blocked": "reachable without the obstacles, but no verified collision-free solution found",
    "infeasible": "the target lies inside a solid (or within the formulation's clearance of one)",
    "unreachable": "outside the reach ball about the shoulder",
    "not_solved": "inside the reach ball, but no verified solution even without the obstacles",
    "error": "the solve raised an error (the reason column says which)",
}

MAP_SCHEMA = pa.schema(
    [
        ("point", pa.int64()),  # index in the grid, x fastest
        ("x_mm", pa.float64()),
        ("y_mm", pa.float64()),
        ("z_mm", pa.float64()),
        ("status", pa.string()),  # one of STATUSES
        ("reachable", pa.bool_()),  # a verified solution ignoring the obstacles exists
        ("collision_free", pa.bool_()),  # a verified collision-free solution exists
        ("n_solutions", pa.int32()),  # distinct verified collision-free solutions, single solve + multi-start
        #                               (at most 1 + starts; null: starts = 0)
        ("clearance_mm", pa.float64()),  # least link-solid distance of the best solution (null: none/no obstacles)
        ("error_mm", pa.float64()),  # position error of the best solution by Drake FK (null: none)
        ("q_rad", pa.list_(pa.float64())),  # joints of the best solution (null: none)
        ("reason", pa.string()),  # why not solved ("" when solved)
        ("seed_solve", pa.int64()),  # seed of the single solve (and of the obstacle-free one)
        ("seed_multistart", pa.int64()),  # seed of the multi-start (null: starts = 0)
        ("time_s", pa.float64()),  # wall time of the point (the only column that varies run to run)
    ]
)

_NO_TIME_LIMIT_S = 3600.0  # attempts bound the work instead (see ReachSettings.attempts)


@dataclasses.dataclass(frozen=True)
class MapTask:
    """One chunk of a map: points ``start .. stop - 1`` of ``grid``."""

    source: ScenarioSource
    settings: ReachSettings  # seed resolved
    grid: Grid
    start: int
    stop: int


class PointSolver:
    """A scenario's models and programs, built once: solves and verifies points.

    Attributes:
        scenario, arm, scene: The loaded scenario, its ``ArmSpec`` and ``Scene``.
        clutter: The cluttered problem (``ik._clutter.ClutterProblem``).
        free: The arm's model without obstacles (FK and the obstacle-free IK).
        verifier: Exact distances to the true shapes (the clutter problem's).
    """

    def __init__(self, source: ScenarioSource, *, attempts: int, starts: int):
        sc = source.load()
        self.scenario = sc
        self.arm = sc.load_arm()
        self.scene = build_scene(sc.obstacles)
        method = "penalty" if sc.solver.name == "nelder-mead" else "constraint"
        options = dataclasses.replace(
            clutter_options(sc, formulation=method), time_budget_s=_NO_TIME_LIMIT_S, max_attempts=attempts
        )
        self.clutter = build_clutter(self.arm, self.scene, options)
        self.verifier = self.clutter.verifier
        self.free = build_model(self.arm)
        self.tolerance_m = options.tolerance_m
        self.free_options = IkOptions(
            solver="snopt", time_budget_s=_NO_TIME_LIMIT_S, max_attempts=attempts, tolerance_m=self.tolerance_m
        )
        self.free_program = build_ik(self.free, self.free_options)
        self.starts = starts
        self.ms_options = dataclasses.replace(
            multistart_options(sc), starts=max(starts, 1), local_solver="snopt", time_budget_s=_NO_TIME_LIMIT_S
        )
        self._lower, self._upper = self.scene.box_bounds_m()

    def solve(self, p_mm: np.ndarray, seed_solve: int, seed_multi: int | None) -> dict:
        """The map's row of point ``p_mm`` (without ``point`` and ``time_s``)."""
        p = mm_to_m(np.asarray(p_mm, dtype=float))
        row = {
            "x_mm": float(p_mm[0]),
            "y_mm": float(p_mm[1]),
            "z_mm": float(p_mm[2]),
            "reachable": False,
            "collision_free": False,
            "n_solutions": 0 if self.starts else None,
            "clearance_mm": None,
            "error_mm": None,
            "q_rad": None,
            "reason": "",
            "seed_solve": seed_solve,
            "seed_multistart": seed_multi,
        }
        if self.arm.distance_to_workspace_m(p) > 0:
            dist = float(np.linalg.norm(p - self.arm.shoulder_m)) * M_TO_MM
            return row | {
                "status": "unreachable",
                "reason": f"{dist:.3f} mm from the shoulder, beyond the reach of {self.arm.reach_m * M_TO_MM:.3f} mm",
            }
        r = self.clutter.solve(p, seed=seed_solve)
        candidates = [r.q] if r.success else []
        task = Task(p, tolerance_m=self.tolerance_m, clearance_m=self.clutter.options.required_clearance_m)
        if self.starts and r.status != "infeasible":
            score, accept_q = self.clutter.multistart_hooks(p)
            assert seed_multi is not None  # solve_chunk passes it whenever starts > 0
            ms = multistart(
                self.free,
                p,
                options=self.ms_options,
                seed=seed_multi,
                score=score,
                accept=accept_q,
                ik_options=self.free_options,
            )
            candidates += [s.q for s in ms.solutions]
        verified = []  # (q, error, distance), each through the one acceptance
        for q in candidates:
            ok, figures = accept(self.free, q, task, self.verifier)
            if ok:
                verified.append(
                    (
                        q,
                        figures["error_mm"] / M_TO_MM,
                        figures["min_distance_mm"] / M_TO_MM if figures["min_distance_mm"] is not None else math.inf,
                    )
                )
        distinct: list[np.ndarray] = []
        for q, _, _ in verified:
            if not distinct or np.min(joint_distance(self.arm, np.array(distinct), q)) > self.ms_options.distinct_rad:
                distinct.append(q)
        if verified:
            q, err, dist = max(verified, key=lambda t: t[2])  # the largest clearance (the first among ties)
            return row | {
                "status": "solved",
                "reachable": True,
                "collision_free": True,
                "n_solutions": len(distinct) if self.starts else None,
                "clearance_mm": dist * M_TO_MM if np.isfinite(dist) else None,
                "error_mm": err * M_TO_MM,
                "q_rad": [float(v) for v in q],
            }
        free = solve_ik(self.free, p, options=self.free_options, program=self.free_program, seed=seed_solve)
        reachable = free.success and self.free.position_error_m(free.q, p) <= self.tolerance_m
        # Reasons name counts, not times: rows do not depend on the machine (time_s apart).
        tried = f"{r.attempts} attempt(s) of the {self.clutter.options.formulation} formulation" + (
            f" and {self.starts} multi-start solve(s)" if self.starts else ""
        )
        if r.status == "infeasible":
            status, reason = "infeasible", r.reason
        elif reachable:
            status = "blocked"
            reason = f"reachable without the obstacles, but no verified collision-free solution in {tried}"
        else:
            status = "not_solved"
            reason = f"no verified solution in {free.attempts} attempt(s) even without the obstacles"
        return row | {"status": status, "reachable": bool(reachable), "reason": reason}


_CACHE: dict[tuple, PointSolver] = {}
_CACHE_SIZE = 8


def point_solver(source: ScenarioSource, *, attempts: int, starts: int) -> PointSolver:
    """This process's ``PointSolver`` of ``source`` (built on first use, then reused)."""
    key = (source.path, source.sha256, attempts, starts)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = PointSolver(source, attempts=attempts, starts=starts)
    return _CACHE[key]


def clear_cache() -> None:
    """Forget this process's built models (the next chunk builds them again)."""
    _CACHE.clear()


def solve_chunk(task: MapTask) -> list[dict]:
    """The rows of one chunk (the function Dask runs); a failing point is a row with status ``error``."""
    s = task.settings
    solver = point_solver(task.source, attempts=s.attempts, starts=s.starts)
    assert s.seed is not None  # resolved by plan_map
    rows = []
    for index, p_mm in zip(range(task.start, task.stop), task.grid.points_mm(task.start, task.stop)):
        seed_solve, seed_multi = point_seeds(s.seed, index)
        t0 = time.perf_counter()
        try:
            row = solver.solve(p_mm, seed_solve, seed_multi if s.starts else None)
        except Exception as e:  # noqa: BLE001 -- a bad point is a row, not a failed map
            row = {
                "x_mm": float(p_mm[0]),
                "y_mm": float(p_mm[1]),
                "z_mm": float(p_mm[2]),
                "status": "error",
                "reachable": False,
                "collision_free": False,
                "n_solutions": None,
                "clearance_mm": None,
                "error_mm": None,
                "q_rad": None,
                "reason": f"{type(e).__name__}: {e}",
                "seed_solve": seed_solve,
                "seed_multistart": seed_multi if s.starts else None,
            }
        row["point"] = index
        row["time_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows
