"""The grid points of a reachability map, solved a chunk at a time and verified (the workers' side).

Per point p of a chunk:

1. outside the reach ball about the shoulder (``Arm.reach_m``, a bound no
   configuration exceeds): ``unreachable``, no solve; the target inside a
   true solid (or within the scenario's clearance of one), or the base link
   through one: ``infeasible``, no solve;
2. the LM stage: ``LM_STARTS x (1 + starts)`` seeded random starts (the
   first ``LM_STARTS`` from the single solve's seed, the rest from the
   multi-start's), solved by Levenberg-Marquardt on the chain kernel for the
   position task alone (``ik._fast.lm_solve_many``: one compiled call for
   every unfinished point of the chunk, ``2 x (1 + starts)`` starts a point
   per round); each answer the kernel claims converged that is not within
   ``distinct_rad`` of one already kept is put to the one acceptance
   (``ik._acceptance.accept``: Drake FK, joint limits, exact SceneGraph
   distances >= the scenario's clearance), until ``1 + starts`` distinct
   verified solutions are kept.  The order is a compiled guess's, never a
   decision: an answer with no link axis point in a bounding box grown by
   the clearance and the link radius (``scene._point_kernel.PointCounter``)
   goes to the acceptance at once; the others wait until the point's starts
   are spent, and are then taken fewest such points first, each screened by
   SceneGraph's ``HasCollisions`` before (an overlap: the acceptance would
   refuse it);
3. when the LM stages kept none: the scenario's cluttered solve (``ik._clutter``:
   SNOPT's constraint formulation, or the penalty method for ``nelder-mead``), bounded
   by counts, never by time (attempts; each SNOPT solve's ``max_solver_iterations``;
   ``STALL_ATTEMPTS`` restarts in a row without progress), its answer put to ``accept``;
4. when nothing verified was found, whether p is ``reachable`` at all
   (``blocked``) or not (``not_solved``): an LM answer that passes ``accept``
   without the obstacles (Drake FK, limits), else an obstacle-free SNOPT IK.

The models are built once per worker process and scenario (a module-level
cache keyed by the scenario's path, text hash and settings; ``prepare_chunk``
builds them before a map's clock starts); tasks carry only the scenario's
text and numbers.  Rows do not depend on the chunking nor on the workers:
each point's starts come from its own seeds.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._acceptance import DistancesOnly, Task, accept
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._fast import fast_solver, lm_solve_many
from drake_hyperik.ik._program import build_ik
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.reach._directions import fibonacci_directions, pose_starts, tool_frames
from drake_hyperik.reach._fallback import free_options, free_text, tried_text
from drake_hyperik.reach._grid import Grid, ReachSettings, ScenarioSource, chunk_seeds
from drake_hyperik.scenario._options import clutter_options, multistart_options
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._point_kernel import PointCounter
from drake_hyperik.scene._verify import filter_fixed_links_from_obstacles
from drake_hyperik.units import M_TO_MM, mm_to_m

LM_STARTS = 8  # LM starts per solution sought: 8 x (1 + starts) a point (a count, never a time)
DIRECTIONS, ROLLS = 26, 2  # the second stage's approach directions and rolls about each
FOCUS_GOALS, FOCUS_STARTS = 4, 4  # its first goals (the two directions nearest the way in) take 4 starts each

_NO_TIME_LIMIT_S = 3600.0  # attempts bound the work instead (see ReachSettings.attempts)
# The fallback's restarts end once this many in a row bring no verified answer nor progress (``ik._stall``;
# the scenario's ``stall_attempts`` when lower): a count.  The point stays ``blocked``, its reason says so.
STALL_ATTEMPTS = 2


@dataclasses.dataclass(frozen=True)
class MapTask:
    """One chunk of a map: points ``start .. stop - 1`` of ``grid``."""

    source: ScenarioSource
    settings: ReachSettings  # seed resolved
    grid: Grid
    start: int
    stop: int


@dataclasses.dataclass
class _Point:
    """A point of the chunk on its way through the LM stage."""

    p: np.ndarray  # m
    row: dict
    task: Task
    starts: np.ndarray  # (K, nq) plant positions: the first LM_STARTS, then the multi-start's when drawn
    more: int | None = None  # seed of the multi-start's starts, drawn when a round first needs them
    next_start: int = 0
    solves: int = 0
    kept: list = dataclasses.field(default_factory=list)  # (q, error m, clearance m), each accepted
    waiting: list = dataclasses.field(default_factory=list)  # (axis points near boxes, solve, q): tried last
    reached: np.ndarray | None = None  # an LM answer the kernel claims converged (obstacle-free candidate)
    seconds: float = 0.0

    @property
    def has_starts(self) -> bool:
        """Starts are left for another LM round (drawn, or the multi-start's still to draw)."""
        return self.next_start < len(self.starts) or self.more is not None


class PointSolver:
    """A scenario's models and programs, built once: solves and verifies a chunk's points.

    Attributes:
        scenario, arm, scene: The loaded scenario, its ``Arm`` and ``Scene``.
        clutter: The cluttered problem (``ik._clutter.ClutterProblem``), the fallback.
        free: The arm's model without obstacles (FK, the LM kernel, the obstacle-free IK).
        verifier: Exact distances to the true shapes (the clutter problem's).
        seconds: Where this process's time went (s), by stage (read by ``hyperik bench reach``).
        counts: The fallback's points, SNOPT solves, those the iteration cap stopped, obstacle-free solves (the same).
    """

    def __init__(self, source: ScenarioSource, *, attempts: int, starts: int):
        sc = source.load()
        self.scenario = sc
        self.arm = sc.load_arm()
        self.scene = build_scene(sc.obstacles)
        formulation = "penalty" if sc.solver.name == "nelder-mead" else "constraint"
        base = clutter_options(sc, formulation=formulation)
        stall = min(base.stall_attempts, STALL_ATTEMPTS) or STALL_ATTEMPTS
        options = dataclasses.replace(base, time_budget_s=_NO_TIME_LIMIT_S, max_attempts=attempts, stall_attempts=stall)
        self.clutter = build_clutter(self.arm, self.scene, options)
        self.verifier = self.clutter.verifier
        # Pairs of fixed bodies and obstacles are outside the verification (no joint moves them): filtered
        # here too, so that HasCollisions flags only overlaps the acceptance refuses.
        filter_fixed_links_from_obstacles(self.verifier.model)
        checked = bool(self.scene.parts) or self.verifier.self_collision
        self._distances = DistancesOnly(self.verifier) if checked else None
        self.free = build_model(self.arm)
        self.fast = fast_solver(self.free)
        self.tolerance_m = options.tolerance_m
        self.clearance_m = options.required_clearance_m
        self.attempts = attempts
        self.free_options = free_options(attempts, self.tolerance_m, STALL_ATTEMPTS, _NO_TIME_LIMIT_S)
        self._free_program = None
        self.starts = starts
        self.distinct_rad = multistart_options(sc).distinct_rad
        self._continuous = ~(np.isfinite(self.arm.q_lower) | np.isfinite(self.arm.q_upper))
        self._wrap = bool(np.any(self._continuous))
        self._distinct2 = self.distinct_rad**2
        self._lower, self._upper = self.scene.box_bounds_m()
        self._boxes_lo, self._boxes_hi = self._lower - self.clearance_m, self._upper + self.clearance_m
        # The LM stage's order: link axis points in the boxes grown by the clearance and the link radius
        # (an answer with none passed the screen and the acceptance in every case measured; a guess, never a check).
        grow = self.clearance_m + float(self.arm.link_radius_m)
        near = self._distances is not None and len(self._lower)
        self._near = PointCounter(self.arm, self._lower, self._upper, grow_m=grow, axis_only=True) if near else None
        far = np.full(3, 1e3)  # a point in no solid: only the base link's test can fire
        self._base_blocked = bool(self.scene.parts) and bool(self.scene.infeasibility(self.arm, far))
        self.seconds = {"lm": 0.0, "screen": 0.0, "accept": 0.0, "lm_directions": 0.0, "fallback": 0.0}
        self.counts = {"points": 0, "solves": 0, "at_cap": 0, "free_solves": 0}
        # The second stage's pose targets without their position: R_WT row-major after three zeros.
        tool_axis = np.asarray(self.arm.tool_axis, float)
        d = fibonacci_directions(DIRECTIONS)
        goals = np.array(
            [np.concatenate([np.zeros(3), R.reshape(9)]) for v in d for R in tool_frames(v, tool_axis, ROLLS)]
        )
        self._pose_goals = (goals, np.repeat(d, ROLLS, axis=0), self._lower, self._upper)

    @property
    def free_program(self):
        """The obstacle-free SNOPT program (built on first use: most maps never need it)."""
        if self._free_program is None:
            self._free_program = build_ik(self.free, self.free_options)
        return self._free_program

    def warm_up(self) -> None:
        """Run once what a point runs (loads numba's cache, warms Drake's queries), so a map's first chunk
        does not pay it: the LM kernels, the box count, the screen and the acceptance (its verdict unused)."""
        p = self.arm.shoulder_m + np.array([0.0, 0.0, 0.5 * self.arm.reach_m])
        q = self.arm.q_default
        lm_solve_many(self.free, p[None, :], q[None, :])
        pose_starts(self.fast, p, *self._pose_goals, rng=np.random.default_rng(0), focus=(0, 0))
        if self._near is not None:
            self._near.counts(q[None, :])
        if self._distances is not None:
            self.verifier.model.query_object(q).HasCollisions()
        accept(self.free, q, Task(p, tolerance_m=self.tolerance_m, clearance_m=self.clearance_m), self._distances)

    def infeasibility(self, p: np.ndarray) -> str:
        """Why no collision-free answer at ``p`` can exist ("" when none is known): true shapes, clearance."""
        if self._base_blocked or bool(((p >= self._boxes_lo) & (p <= self._boxes_hi)).all(axis=1).any()):
            return self.scene.infeasibility(self.arm, p, clearance_m=self.clearance_m)
        return ""

    def _starts(self, seed_solve: int) -> np.ndarray:
        """The point's first ``LM_STARTS`` LM starts, from ``seed_solve``."""
        fs = self.fast
        return fs.start_lo + fs.start_span * fs.generator(seed_solve).random((LM_STARTS, fs.nq))

    def _more_starts(self, seed_multi: int) -> np.ndarray:
        """The point's other ``LM_STARTS x starts`` LM starts, from ``seed_multi`` (drawn when first needed)."""
        fs = self.fast
        return fs.start_lo + fs.start_span * fs.generator(seed_multi).random((LM_STARTS * self.starts, fs.nq))

    def _screen_and_accept(self, pt: _Point, q: np.ndarray, *, screen: bool = True) -> None:
        """Keep ``q`` when it is new (beyond ``distinct_rad``) and passes the one acceptance.

        ``screen``: ask SceneGraph's ``HasCollisions`` first (cheaper than the exact distances when it fires).
        """
        for kept in pt.kept:  # wrapped joint distance, as ik.multistart.joint_distance
            d = kept[0] - q
            if self._wrap:
                d = np.where(self._continuous, np.mod(d + math.pi, 2 * math.pi) - math.pi, d)
            if float(d @ d) <= self._distinct2:
                return  # the same solution again
        t0 = time.perf_counter()
        if screen and self._distances is not None and self.verifier.model.query_object(q).HasCollisions():
            self.seconds["screen"] += time.perf_counter() - t0
            return  # an overlap with a true shape (or, self-collision on, between links): accept would refuse
        t1 = time.perf_counter()
        self.seconds["screen"] += t1 - t0
        ok, figures = accept(self.free, q, pt.task, self._distances)
        self.seconds["accept"] += time.perf_counter() - t1
        if ok:
            d_mm = figures.get("min_distance_mm")
            pt.kept.append((q, figures["error_mm"] / M_TO_MM, math.inf if d_mm is None else d_mm / M_TO_MM))

    def _lm_stage(self, points: list[_Point]) -> None:
        """Rounds of one kernel call over every unfinished point, each answer screened and accepted."""
        want = 1 + self.starts
        per_round = 2 * want
        active = list(points)
        while active:
            t0 = time.perf_counter()
            for pt in active:
                if pt.more is not None and pt.next_start + per_round > len(pt.starts):
                    pt.starts = np.vstack([pt.starts, self._more_starts(pt.more)])
                    pt.more = None
            batch = [(pt, pt.starts[pt.next_start : pt.next_start + per_round]) for pt in active]
            targets = np.repeat(np.array([pt.p for pt, _ in batch]), [len(s) for _, s in batch], axis=0)
            Q, err, _ = lm_solve_many(self.free, targets, np.vstack([s for _, s in batch]))
            near = self._near.counts(Q).tolist() if self._near is not None else None
            dt = time.perf_counter() - t0
            self.seconds["lm"] += dt
            share = dt / len(batch)
            errs, tol = err.tolist(), self.tolerance_m  # plain floats: 24 comparisons a point
            k = 0
            for pt, s in batch:
                t1 = time.perf_counter()
                pt.next_start += len(s)
                pt.solves += len(s)
                for j in range(k, k + len(s)):
                    if errs[j] <= tol and len(pt.kept) < want:
                        if pt.reached is None:
                            pt.reached = Q[j]
                        if near is None or near[j] == 0:
                            self._screen_and_accept(pt, Q[j], screen=near is None)
                        else:
                            pt.waiting.append((near[j], pt.solves - len(s) + j - k, Q[j]))
                k += len(s)
                if pt.waiting and (len(pt.kept) >= want or not pt.has_starts):
                    pt.waiting.sort(key=lambda w: w[:2])  # fewest near points first, then solve order
                    for _, _, q in pt.waiting:
                        if len(pt.kept) < want:
                            self._screen_and_accept(pt, q)
                    pt.waiting.clear()
                pt.seconds += share + time.perf_counter() - t1
            active = [pt for pt in active if len(pt.kept) < want and pt.has_starts]

    def _directions_stage(self, pt: _Point, seed_solve: int) -> None:
        """Pose LM along approach directions as starts, then position LM, for a point the first stage missed.

        Where every position-only answer hits something (a target close to a face), the way in is along
        few directions: ``_directions.pose_starts`` (``DIRECTIONS`` x ``ROLLS`` goals, the nearest the way
        in first); the orientation is never asked, the poses only spread the starts.
        """
        t0 = time.perf_counter()
        p = pt.p
        rng = np.random.default_rng([seed_solve, 1])
        Q0 = pose_starts(self.fast, p, *self._pose_goals, rng=rng, focus=(FOCUS_GOALS, FOCUS_STARTS))
        Q, err, _ = lm_solve_many(self.free, np.tile(p, (len(Q0), 1)), Q0)
        pt.solves += 2 * len(Q0)
        dt = time.perf_counter() - t0
        self.seconds["lm_directions"] += dt
        pt.seconds += dt
        t1 = time.perf_counter()
        for q, e in zip(Q, err):
            if e <= self.tolerance_m and len(pt.kept) < 1 + self.starts:
                if pt.reached is None:
                    pt.reached = q
                self._screen_and_accept(pt, q)
        pt.seconds += time.perf_counter() - t1
        if pt.kept:
            pt.row["stage"] = "lm_directions"

    def _fallback(self, pt: _Point, seed_solve: int) -> None:
        """The scenario's cluttered solve, then obstacle-free reachability, for a point the LM stage missed."""
        t0 = time.perf_counter()
        p, row = pt.p, pt.row
        r = self.clutter.solve(p, seed=seed_solve)
        capped = r.checks.get("attempts_at_cap")  # None: no SNOPT/IPOPT restarts ran (the LM stage's answer)
        for key, n in (("points", 1), ("solves", 0 if capped is None else r.attempts), ("at_cap", capped or 0)):
            self.counts[key] += n
        if r.success:
            ok, figures = accept(self.free, r.q, pt.task, self._distances)
            if ok:
                d_mm = figures.get("min_distance_mm")
                pt.kept.append(
                    (
                        np.asarray(r.q, float),
                        figures["error_mm"] / M_TO_MM,
                        math.inf if d_mm is None else d_mm / M_TO_MM,
                    )
                )
                pt.row["stage"] = "clutter"
        if not pt.kept:
            tried = tried_text(pt.solves, r, self.clutter.options)
            reachable = pt.reached is not None and accept(self.free, pt.reached, Task(p, self.tolerance_m))[0]
            free = None
            if not reachable and r.status != "infeasible":
                free = solve_ik(self.free, p, options=self.free_options, program=self.free_program, seed=seed_solve)
                reachable = free.success and accept(self.free, free.q, Task(p, self.tolerance_m))[0]
                self.counts["free_solves"] += free.attempts
            # Reasons name counts, not times: rows do not depend on the machine (time_s apart).
            if r.status == "infeasible":
                status, reason = "infeasible", r.reason
            elif reachable:
                status = "blocked"
                reason = f"reachable without the obstacles, but no verified collision-free solution in {tried}"
            else:
                status = "not_solved"
                reason = f"no verified solution in {tried}, nor in {free_text(free, self.free_options)}"
            row.update({"status": status, "reachable": bool(reachable), "reason": reason})
        dt = time.perf_counter() - t0
        self.seconds["fallback"] += dt
        pt.seconds += dt

    def _finish(self, pt: _Point) -> None:
        """The row of a point with kept solutions: the one of largest clearance (the first among ties)."""
        q, err, dist = max(pt.kept, key=lambda t: t[2])
        pt.row.update(
            {
                "status": "solved",
                "reachable": True,
                "collision_free": True,
                "stage": pt.row["stage"] or "lm",
                "n_solutions": len(pt.kept) if self.starts else None,
                "clearance_mm": dist * M_TO_MM if math.isfinite(dist) else None,
                "error_mm": err * M_TO_MM,
                "q_rad": [float(v) for v in q],
            }
        )

    def solve_points(self, indices, points_mm: np.ndarray, seeds: list[tuple[int, int | None]]) -> list[dict]:
        """The map's rows of ``points_mm`` (grid ``indices``; ``seeds`` (single, multi-start) per point)."""
        rows, todo = [], []
        for index, p_mm, (seed_solve, seed_multi) in zip(indices, points_mm, seeds):
            t0 = time.perf_counter()
            p = mm_to_m(np.asarray(p_mm, dtype=float))
            row = {
                "point": int(index),
                "x_mm": float(p_mm[0]),
                "y_mm": float(p_mm[1]),
                "z_mm": float(p_mm[2]),
                "status": "",
                "reachable": False,
                "collision_free": False,
                "n_solutions": 0 if self.starts else None,
                "clearance_mm": None,
                "error_mm": None,
                "q_rad": None,
                "stage": None,
                "reason": "",
                "seed_solve": seed_solve,
                "seed_multistart": seed_multi,
            }
            rows.append(row)
            if self.arm.distance_to_workspace_m(p) > 0:
                dist = float(np.linalg.norm(p - self.arm.shoulder_m)) * M_TO_MM
                row |= {
                    "status": "unreachable",
                    "reason": f"{dist:.3f} mm from the shoulder, beyond the "
                    f"reach of {self.arm.reach_m * M_TO_MM:.3f} mm",
                }
            elif reason := self.infeasibility(p):
                row |= {"status": "infeasible", "reason": reason}
            else:
                task = Task(p, tolerance_m=self.tolerance_m, clearance_m=self.clearance_m)
                todo.append(_Point(p, row, task, self._starts(seed_solve), (seed_multi or 0) if self.starts else None))
            row["time_s"] = time.perf_counter() - t0
        self._lm_stage(todo)
        for pt in todo:
            if not pt.kept:
                self._directions_stage(pt, pt.row["seed_solve"])
            if not pt.kept:
                self._fallback(pt, pt.row["seed_solve"])
            if pt.kept:
                self._finish(pt)
            pt.row["time_s"] += pt.seconds
        return rows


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


def prepare_chunk(task: MapTask) -> None:
    """Build this process's models for ``task``'s map and run the kernel once (before a map's clock starts)."""
    point_solver(task.source, attempts=task.settings.attempts, starts=task.settings.starts).warm_up()


def solve_chunk(task: MapTask) -> list[dict]:
    """The rows of one chunk (the function Dask runs); a failing chunk gives its points rows with status ``error``.

    The points are solved together (one kernel call a round); when that raises, each point is solved on
    its own, so one bad point is one ``error`` row.
    """
    s = task.settings
    solver = point_solver(task.source, attempts=s.attempts, starts=s.starts)
    assert s.seed is not None  # resolved by plan_map
    indices = list(range(task.start, task.stop))
    points = task.grid.points_mm(task.start, task.stop)
    seeds = [(a, b if s.starts else None) for a, b in chunk_seeds(s.seed, task.start, task.stop)]
    try:
        return solver.solve_points(indices, points, seeds)
    except Exception:  # noqa: BLE001 -- find the bad point: each alone
        pass
    rows = []
    for index, p_mm, seed in zip(indices, points, seeds):
        t0 = time.perf_counter()
        try:
            rows.extend(solver.solve_points([index], p_mm[None, :], [seed]))
        except Exception as e:  # noqa: BLE001 -- a bad point is a row, not a failed map
            row = dict.fromkeys(["n_solutions", "clearance_mm", "error_mm", "q_rad", "stage"])
            row |= {"point": index, "status": "error", "reachable": False, "collision_free": False}
            row |= {"x_mm": float(p_mm[0]), "y_mm": float(p_mm[1]), "z_mm": float(p_mm[2])}
            row |= {"reason": f"{type(e).__name__}: {e}", "seed_solve": seed[0], "seed_multistart": seed[1]}
            rows.append(row | {"time_s": time.perf_counter() - t0})
    return rows
