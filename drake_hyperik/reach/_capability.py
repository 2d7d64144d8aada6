"""One grid point of a capability map, solved along every approach direction and verified (workers' side).

Per point p and direction d_j (``reach._directions``), the question is: is
there a collision-free configuration with the tool point at p and the tool
axis within the tolerance T of d_j?  Per point:

1. outside the reach ball about the shoulder: ``unreachable``, no solve; a
   target inside a solid (or within the clearance of one), or a base link
   through one: ``infeasible``, no solve;
2. per direction, the cheap stage: Levenberg-Marquardt on the chain kernel
   (``ik._fast``) towards the pose (p, R_WT) whose tool axis R_WT t is d_j, at
   ``rolls`` rolls about d_j (the roll is free), from warm starts first --
   the joints of the nearest direction already reached at this point, then
   those of this direction at the previous point of the chunk -- then
   seeded random starts; a converged answer is screened by exact distances
   (``scene._verify``) and then put to the one acceptance;
3. when the cheap stage found nothing: SNOPT with the approach constraint
   (``ik._clutter``, the constraint formulation, one problem per direction
   built on first use), at most ``attempts`` local solves;
4. every claim is ``ik._acceptance.accept`` with ``approach_axis`` d_j,
   ``approach_angle_rad`` T and the scenario's clearance, from the returned
   joints (Drake FK, exact SceneGraph distances).

Seeds: pair (p, j) uses the j-th of N seeds from ``SeedSequence([seed, p])``
for both its random starts and its SNOPT solve; rows record all N.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np
import pyarrow as pa

from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._acceptance import DistancesOnly, Task, accept
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.reach._directions import DirectionSettings, tool_frames
from drake_hyperik.reach._grid import Grid, ScenarioSource
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.units import M_TO_MM, mm_to_m

CAPABILITY_STATUSES = {
    "solved": "at least one direction reached, verified collision free",
    "not_reached": "no direction reached by the cheap stage nor by SNOPT with the approach constraint",
    "infeasible": "the target lies inside a solid (or within the clearance of one), or the base link does",
    "unreachable": "outside the reach ball about the shoulder",
    "error": "the solve raised an error (the reason column says which)",
}

CAPABILITY_SCHEMA = pa.schema(
    [
        ("point", pa.int64()),  # index in the grid, x fastest
        ("x_mm", pa.float64()),
        ("y_mm", pa.float64()),
        ("z_mm", pa.float64()),
        ("status", pa.string()),  # one of CAPABILITY_STATUSES
        ("directions", pa.int32()),  # N
        ("reachability_index", pa.float64()),  # reached / N
        ("directions_reached", pa.list_(pa.int32())),  # indices into directions.json, ascending
        ("q_rad", pa.list_(pa.list_(pa.float64()))),  # joints of each reached direction (same order)
        ("clearance_mm", pa.list_(pa.float64())),  # least exact link-solid distance of each (null: no obstacles)
        ("approach_angle_deg", pa.list_(pa.float64())),  # tool axis to the direction, of each
        ("stage", pa.list_(pa.string())),  # lm or snopt, of each
        ("seeds", pa.list_(pa.int64())),  # the seed of every (point, direction) pair, all N
        ("lm_solves", pa.int32()),  # LM local solves of the point
        ("snopt_solves", pa.int32()),  # SNOPT local solves of the point
        ("reason", pa.string()),
        ("time_s", pa.float64()),  # wall time of the point (the only column that varies run to run)
    ]
)

_NO_TIME_LIMIT_S = 3600.0  # attempts bound the work


@dataclasses.dataclass(frozen=True)
class CapabilityTask:
    """One chunk of a capability map: points ``start .. stop - 1`` of ``grid`` along every direction.

    Attributes:
        source: The scenario (tool axis already applied to its text).
        directions: The directions' settings.
        seed: The map's seed.
        attempts: SNOPT local solves per pair when the cheap stage fails (0: none).
        snopt_iterations: Major-iteration cap of each of those solves.
        lm_starts: Starts of the cheap stage per pair (warm ones included).
        rolls: Rolls about the direction per start.
        grid, start, stop: The points.
    """

    source: ScenarioSource
    directions: DirectionSettings
    seed: int
    attempts: int
    lm_starts: int
    rolls: int
    grid: Grid
    start: int
    stop: int
    snopt_iterations: int = 100


def pair_seeds(seed: int, index: int, count: int) -> list[int]:
    """The seeds of point ``index``'s ``count`` pairs, from ``SeedSequence([seed, index])``."""
    return [int(v) for v in np.random.SeedSequence([seed, index]).generate_state(count, dtype=np.uint32)]


class PairSolver:
    """A scenario's models, built once: solves and verifies (point, direction) pairs.

    Attributes:
        scenario, arm, scene: The loaded scenario, its ``Arm`` and ``Scene``.
        free: The arm's model without obstacles (FK, the LM kernel).
        verifier: Exact distances to the true shapes.
        directions: (N, 3) unit directions; ``tolerance_rad`` the approach angle allowed.
    """

    def __init__(
        self,
        source: ScenarioSource,
        directions: np.ndarray,
        tolerance_rad: float,
        *,
        attempts: int,
        snopt_iterations: int = 300,
    ):
        sc = source.load()
        self.scenario = sc
        self.arm = sc.load_arm()
        self.scene = build_scene(sc.obstacles)
        self.options = dataclasses.replace(
            clutter_options(sc, formulation="constraint"),
            time_budget_s=_NO_TIME_LIMIT_S,
            max_attempts=max(attempts, 1),
            approach_axis=None,
            max_solver_iterations=snopt_iterations,
        )
        self.attempts = attempts
        self.free = build_model(self.arm)
        self.fast = fast_solver(self.free)
        self.base = build_clutter(self.arm, self.scene, self.options)  # position only (LM first, then SNOPT)
        self.verifier = self.base.verifier
        self._distances = DistancesOnly(self.verifier)
        self.clearance_m = self.options.required_clearance_m
        self.tolerance_m = self.options.tolerance_m
        self.directions = np.asarray(directions, float).reshape(-1, 3)
        self.tolerance_rad = float(tolerance_rad)
        self.tool_axis = np.asarray(self.arm.tool_axis, float)
        self._frames: dict[tuple[int, int], list[np.ndarray]] = {}
        self._problems: dict[int, object] = {}
        # Where this process's time went (s), by stage: read by ``hyperik bench reach``, not recorded in rows.
        self.seconds = {"lm": 0.0, "screen": 0.0, "accept": 0.0, "snopt_build": 0.0, "snopt": 0.0}
        self._lower, self._upper = self.scene.box_bounds_m()
        far = np.full(3, 1e3)
        self._base_blocked = bool(self.scene.parts) and bool(self.scene.infeasibility(self.arm, far))
        # Warm-start order: the earlier directions nearest to each direction.
        cos = self.directions @ self.directions.T
        self._nearer = [list(np.argsort(-cos[j, :j], kind="stable")) for j in range(len(self.directions))]

    def solve_position(self, p: np.ndarray, seed: int) -> tuple[np.ndarray | None, dict | None, int]:
        """A position-only task (no approach axis): ``ik._clutter`` (LM first, then SNOPT), then ``accept``."""
        r = self.base.solve(p, seed=seed)
        if not r.success:
            return None, None, r.attempts
        task = Task(p, tolerance_m=self.tolerance_m, clearance_m=self.clearance_m)
        ok, figures = accept(self.free, r.q, task, self._distances if self.scene.parts else None)
        return (np.asarray(r.q, float), figures, r.attempts) if ok else (None, None, r.attempts)

    def infeasibility(self, p: np.ndarray) -> str:
        """Why no collision-free answer at ``p`` can exist ("" when none is known), as ``ClutterProblem``."""
        m = self.clearance_m
        boxed = (p >= self._lower - m) & (p <= self._upper + m)
        if self._base_blocked or bool(np.any(np.all(boxed, axis=1))):
            return self.scene.infeasibility(self.arm, p, clearance_m=m)
        return ""

    def task(self, p: np.ndarray, j: int) -> Task:
        return Task(
            p,
            tolerance_m=self.tolerance_m,
            approach_axis=self.directions[j],
            approach_angle_rad=self.tolerance_rad,
            clearance_m=self.clearance_m,
        )

    def _goals(self, p: np.ndarray, j: int, rolls: int) -> list[np.ndarray]:
        key = (j, rolls)
        if key not in self._frames:
            self._frames[key] = tool_frames(self.directions[j], self.tool_axis, rolls)
        return [np.concatenate([p, R.reshape(9)]) for R in self._frames[key]]

    def _claim(self, q: np.ndarray, task: Task) -> dict | None:
        """The figures of ``q`` when it answers ``task`` (screened by exact distances, then ``accept``)."""
        t0 = time.perf_counter()
        if self.scene.parts:
            if self.verifier.model.query_object(q).HasCollisions():
                self.seconds["screen"] += time.perf_counter() - t0
                return None  # an overlap (a true shape or the arm's own unfiltered pairs): accept would refuse
            report = self.verifier.check(q, count_points=False)
            if not report.collision_free or report.min_distance_m < self.clearance_m:
                self.seconds["screen"] += time.perf_counter() - t0
                return None  # accept would refuse it; the cheap screen spares its FK
        t1 = time.perf_counter()
        self.seconds["screen"] += t1 - t0
        ok, figures = accept(self.free, q, task, self._distances if self.scene.parts else None)
        self.seconds["accept"] += time.perf_counter() - t1
        return figures if ok else None

    def cheap(
        self, p: np.ndarray, j: int, warm: list[np.ndarray], seed: int, *, starts: int, rolls: int
    ) -> tuple[np.ndarray | None, dict | None, int]:
        """The cheap stage of pair (p, j): ``(q, figures, LM solves)``; q None when nothing verified."""
        fs, task = self.fast, self.task(p, j)
        goals = self._goals(p, j, rolls)
        rng = None
        solves = 0
        for k in range(starts):
            if k < len(warm):
                q0 = fs.to_chain(warm[k])
            else:
                if rng is None:
                    rng = fs.generator(seed)
                q0 = fs.random_start(rng)
            for goal in goals:
                solves += 1
                t0 = time.perf_counter()
                q, ep, er, _ = fs.local(goal, q0, max_iterations=40, converge_m=1e-13, converge_rad=1e-12)
                self.seconds["lm"] += time.perf_counter() - t0
                if not (ep <= self.tolerance_m and er <= self.tolerance_rad):
                    continue
                q = fs.to_plant(q).copy()
                figures = self._claim(q, task)
                if figures is not None:
                    return q, figures, solves
        return None, None, solves

    @property
    def problems_built(self) -> int:
        """Per-direction SNOPT problems built so far."""
        return len(self._problems)

    def problem(self, j: int):
        """The constraint formulation with the approach constraint along direction j (built on first use)."""
        if j not in self._problems:
            t0 = time.perf_counter()
            o = dataclasses.replace(
                self.options,
                approach_axis=tuple(float(v) for v in self.directions[j]),
                approach_angle_rad=self.tolerance_rad,
                max_attempts=max(self.attempts, 1),
            )
            self._problems[j] = build_clutter(self.arm, self.scene, o)
            self.seconds["snopt_build"] += time.perf_counter() - t0
        return self._problems[j]

    def snopt(self, p: np.ndarray, j: int, seed: int) -> tuple[np.ndarray | None, dict | None, int]:
        """SNOPT with the approach constraint: ``(q, figures, local solves)``; q None when nothing verified."""
        problem = self.problem(j)
        t0 = time.perf_counter()
        r = problem.solve(p, seed=seed)
        self.seconds["snopt"] += time.perf_counter() - t0
        if not r.success:
            return None, None, r.attempts
        ok, figures = accept(self.free, r.q, self.task(p, j), self._distances if self.scene.parts else None)
        return (np.asarray(r.q, float), figures, r.attempts) if ok else (None, None, r.attempts)

    def solve(
        self, p_mm: np.ndarray, seeds: list[int], *, previous: dict[int, np.ndarray], lm_starts: int, rolls: int
    ) -> tuple[dict, dict[int, np.ndarray]]:
        """The row of point ``p_mm`` (without ``point``, ``time_s``) and its reached joints by direction.

        Args:
            seeds: One per direction.
            previous: The reached joints by direction of the chunk's previous point (warm starts).
        """
        p = mm_to_m(np.asarray(p_mm, dtype=float))
        n = len(self.directions)
        row: dict[str, Any]
        row = {
            "x_mm": float(p_mm[0]),
            "y_mm": float(p_mm[1]),
            "z_mm": float(p_mm[2]),
            "directions": n,
            "reachability_index": 0.0,
            "directions_reached": [],
            "q_rad": [],
            "clearance_mm": [],
            "approach_angle_deg": [],
            "stage": [],
            "seeds": list(seeds),
            "lm_solves": 0,
            "snopt_solves": 0,
            "reason": "",
        }
        if self.arm.distance_to_workspace_m(p) > 0:
            dist = float(np.linalg.norm(p - self.arm.shoulder_m)) * M_TO_MM
            return row | {
                "status": "unreachable",
                "reason": f"{dist:.3f} mm from the shoulder, beyond the reach of {self.arm.reach_m * M_TO_MM:.3f} mm",
            }, {}
        reason = self.infeasibility(p)
        if reason:
            return row | {"status": "infeasible", "reason": reason}, {}
        reached: dict[int, np.ndarray] = {}
        lm = sn = 0
        for j in range(n):
            warm = [reached[i] for i in self._nearer[j] if i in reached][:1]
            if j in previous:
                warm.append(previous[j])
            q, figures, k = self.cheap(p, j, warm, seeds[j], starts=max(lm_starts, len(warm)), rolls=rolls)
            lm += k
            stage = "lm"
            if q is None and self.attempts:
                q, figures, k = self.snopt(p, j, seeds[j])
                sn += k
                stage = "snopt"
            if q is None:
                continue
            assert figures is not None  # cheap and snopt return figures with every q
            reached[j] = q
            row["directions_reached"].append(j)
            row["q_rad"].append([float(v) for v in q])
            d = figures.get("min_distance_mm")
            row["clearance_mm"].append(None if d is None else float(d))
            row["approach_angle_deg"].append(float(figures["approach_angle_deg"]))
            row["stage"].append(stage)
        row |= {
            "lm_solves": lm,
            "snopt_solves": sn,
            "reachability_index": len(reached) / n,
            "status": "solved" if reached else "not_reached",
        }
        if not reached:
            row["reason"] = f"no direction reached in {lm} LM solve(s)" + (
                f" and {sn} SNOPT solve(s) with the approach constraint" if self.attempts else ""
            )
        return row, reached


_CACHE: dict[tuple, PairSolver] = {}
_CACHE_SIZE = 8


def pair_solver(
    source: ScenarioSource, directions: DirectionSettings, *, attempts: int, snopt_iterations: int = 100
) -> PairSolver:
    """This process's ``PairSolver`` of ``source`` (built on first use, then reused)."""
    key = (source.path, source.sha256, directions, attempts, snopt_iterations)
    if key not in _CACHE:
        if len(_CACHE) >= _CACHE_SIZE:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = PairSolver(
            source, directions.vectors(), directions.tolerance_rad, attempts=attempts, snopt_iterations=snopt_iterations
        )
    return _CACHE[key]


def clear_pair_cache() -> None:
    """Forget this process's built models."""
    _CACHE.clear()


def solve_capability_chunk(task: CapabilityTask) -> list[dict]:
    """The rows of one chunk (the function Dask runs); a failing point is a row with status ``error``."""
    solver = pair_solver(task.source, task.directions, attempts=task.attempts, snopt_iterations=task.snopt_iterations)
    n = task.directions.count
    rows: list[dict] = []
    previous: dict[int, np.ndarray] = {}
    for index, p_mm in zip(range(task.start, task.stop), task.grid.points_mm(task.start, task.stop)):
        seeds = pair_seeds(task.seed, index, n)
        t0 = time.perf_counter()
        try:
            row, previous = solver.solve(p_mm, seeds, previous=previous, lm_starts=task.lm_starts, rolls=task.rolls)
        except Exception as e:  # noqa: BLE001 -- a bad point is a row, not a failed map
            row = {
                "x_mm": float(p_mm[0]),
                "y_mm": float(p_mm[1]),
                "z_mm": float(p_mm[2]),
                "status": "error",
                "directions": n,
                "reachability_index": 0.0,
                "directions_reached": [],
                "q_rad": [],
                "clearance_mm": [],
                "approach_angle_deg": [],
                "stage": [],
                "seeds": seeds,
                "lm_solves": 0,
                "snopt_solves": 0,
                "reason": f"{type(e).__name__}: {e}",
            }
            previous = {}
        row["point"] = index
        row["time_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows
