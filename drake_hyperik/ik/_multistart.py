"""Multiple IK solutions: the paper's multi-start and global search (Sect. 2.4.2).

* ``multistart`` -- Table 3 with the start filters of Sect. 2.4.2: each round
  samples uniformly distributed points, scores them all at once (Eq. 5 by the
  compiled chain kernel, ``ik._chain_batch.tip_positions``), keeps the best, and starts a local solve from a kept
  point only if no better sample lies within the critical distance and it is
  not within the critical distance of a minimum already found or of a point
  already started from.  Kept points carry over to the next round, where new
  uniform points join them.
* ``global_search`` -- the scatter-search variant (as MATLAB's GlobalSearch):
  trial points from a stratified (Latin hypercube) set and scatter-search
  combinations of the best ones, scored; the best stage-1 point is solved
  first; later trial points are solved only if they pass the score filter
  (below a threshold that rises after a run of rejections) and the distance
  filter (outside every found solution's basin radius).

Distances are in wrapped joint space (joints without limits are continuous).
Solutions are distinct when their wrapped distance exceeds ``distinct_rad``;
duplicates are merged and the basin of attraction records which start went to
which solution (Fig. 7).  Local solves of a round are chosen before any of
them runs and merged in a fixed order, so the result does not depend on how
the solves are scheduled; with a kernel local solver (``lm``, ``auto``) a
round's solves are one compiled call and one Drake FK pass
(``ik._multistart_solves.Collector``), every kept solution through
``ik._acceptance.accept``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable

import numpy as np

from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.arm._plant import ArmModel, as_arm
from drake_hyperik.errors import InputError
from drake_hyperik.ik._chain_batch import joint_distances, tip_positions
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.ik._multistart_solves import (
    Collector,
    StartRecord,
    continuous_mask,
    converged_f_mm2,
    pick_starts,
)
from drake_hyperik.ik._program import IkOptions
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solvers import SOLVERS


@dataclasses.dataclass
class MultiStartOptions:
    """Settings of multi-start and global search.

    Attributes:
        starts: Local solves to run (the paper: 10).
        samples_per_round: Uniform points sampled and scored per round.
        keep_fraction: Fraction of a round's scored points kept as candidates.
        critical_distance_rad: Critical distance of the start filters (wrapped).
        distinct_rad: Solutions closer than this (wrapped) are the same one.
        local_solver: ``auto`` (default: the kernel, SNOPT and IPOPT its fallbacks), ``lm``,
            ``nelder-mead`` (the paper's), ``snopt`` or ``ipopt``.
        max_rounds: Most sampling rounds.
        trial_points: Global search: number of scatter-search trial points.
        stage1_points: Global search: trial points scored before the first solve.
        max_wait: Global search: rejected points before the threshold rises.
        threshold_factor: Global search: relative rise of the score threshold.
        basin_factor: Global search: basin radius = factor x distance start-solution.
        time_budget_s: Stop starting new local solves after this (s).
    """

    starts: int = 10
    samples_per_round: int = 200
    keep_fraction: float = 0.25
    critical_distance_rad: float = math.radians(30)
    distinct_rad: float = math.radians(5)
    local_solver: str = "auto"
    max_rounds: int = 50
    trial_points: int = 1000
    stage1_points: int = 200
    max_wait: int = 20
    threshold_factor: float = 0.2
    basin_factor: float = 0.75
    time_budget_s: float = 60.0

    def __post_init__(self):
        if self.local_solver not in SOLVERS:
            raise InputError("local_solver", self.local_solver, f"is not one of {list(SOLVERS)}")
        for name in ("starts", "samples_per_round", "max_rounds", "trial_points", "stage1_points"):
            if getattr(self, name) < 1:
                raise InputError(name, getattr(self, name), "must be >= 1")
        for name in ("critical_distance_rad", "distinct_rad"):
            if not getattr(self, name) > 0:
                raise InputError(name, getattr(self, name), "must be > 0")


@dataclasses.dataclass
class MultiStartResult:
    """Distinct verified solutions of one target and the basins of attraction."""

    target_m: np.ndarray
    kind: str
    solutions: list[IkResult]
    starts: list[StartRecord]
    seed: int
    elapsed_s: float
    best: IkResult | None
    sampled: int = 0

    def converged_f_mm2(self) -> list[float]:
        """Per solution, f = D^2 (Eq. 5, mm^2) where its local solve converged, before polishing (Fig. 8)."""
        return [converged_f_mm2(s) for s in self.solutions]

    def to_json(self) -> dict:
        return {
            "kind": self.kind,
            "target_mm": (self.target_m * 1000).tolist(),
            "seed": self.seed,
            "local_solves": len(self.starts),
            "points_scored": self.sampled,
            "distinct_solutions": len(self.solutions),
            "elapsed_s": self.elapsed_s,
            "best": self.best.to_json() if self.best is not None else None,
            "solutions": [s.to_json() for s in self.solutions],
            "converged_f_mm2": self.converged_f_mm2(),
            "basins": [
                {
                    "q_start_rad": r.q_start.tolist(),
                    "f_start_mm2": r.f_start_mm2,
                    "f_converged_mm2": r.f_converged_mm2,
                    "f_end_mm2": r.f_end_mm2,
                    "solution": r.solution,
                }
                for r in self.starts
            ],
        }


def joint_distance(arm, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Joint-space distance, wrapped on joints without limits; broadcasts over batches."""
    arm = as_arm(arm)
    d = np.asarray(q1, dtype=float) - np.asarray(q2, dtype=float)
    d = np.where(continuous_mask(arm), wrap_angle(d), d)
    return np.linalg.norm(d, axis=-1)


def _default_score(model, p: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """Eq. 5, f = D^2 (mm^2), of a batch of joints, by the compiled chain kernel (a screening score)."""

    def score(q: np.ndarray) -> np.ndarray:
        e = (tip_positions(model, q) - p) * 1000
        return np.sum(e * e, axis=-1)

    return score


def multistart(
    model: ArmModel,
    p_W_target,
    *,
    options: MultiStartOptions | None = None,
    seed: int = 0,
    score: Callable[[np.ndarray], np.ndarray] | None = None,
    accept: Callable | None = None,
    ik_options: IkOptions | None = None,
    local: Callable | None = None,
) -> MultiStartResult:
    """Multi-start (Table 3) with the critical-distance start filters.

    Args:
        model: The arm model.
        p_W_target: Target P (m).
        options: Settings.
        seed: Seed of the uniform samples (recorded).
        score: Batch score f(q) in mm^2 (default Eq. 5 by the chain kernel; the
            obstacle work passes Eq. 6's penalised score).
        accept: Extra verification of each local answer (see ``solve_ik``).
        ik_options: Base settings of the local solves (tolerance, history...).
        local: ``local(q_start, seed) -> IkResult``, the local solve where an
            answer fails ``accept`` (default ``solve_ik`` from the start; the
            obstacle work passes its solve that keeps clear of the obstacles).
    """
    options = options or MultiStartOptions()
    t0 = time.perf_counter()
    arm = model.arm
    p = np.asarray(p_W_target, dtype=float)
    score = score or _default_score(model, p)
    rng = np.random.default_rng(seed)
    col = Collector(model, p, options, seed, score, accept, ik_options, local)
    draw = fast_solver(model).random_configurations  # random_configurations(arm, ...), the same draws
    pool = np.empty((0, arm.num_positions))
    pool_f = np.empty(0)
    started = np.empty((0, arm.num_positions))
    sampled = 0
    rc = options.critical_distance_rad
    for _ in range(options.max_rounds):
        if len(col.records) >= options.starts or time.perf_counter() - t0 > options.time_budget_s:
            break
        new = draw(rng, options.samples_per_round)
        sampled += len(new)
        if len(pool):
            pool, pool_f = np.vstack([pool, new]), np.concatenate([pool_f, score(new)])
        else:
            pool, pool_f = new, score(new)
        order = np.argsort(pool_f, kind="stable")
        keep = order[: max(1, int(math.ceil(options.keep_fraction * len(order))))]
        # Choose this round's starts before solving any of them.
        chosen, started = _choose_starts(col, pool, pool_f, keep, started, rc)
        if chosen:  # all of the round's local solves at once
            col.solve_round(pool[chosen], pool_f[chosen])
        if len(col.records) >= options.starts:
            break
        # Kept, unused points carry over to the next round (in pool order).
        rest = np.zeros(len(pool), dtype=bool)
        rest[keep] = True
        rest[chosen] = False
        pool, pool_f = pool[rest], pool_f[rest]
    return _finish(col, p, "multistart", seed, t0, sampled, reference=None)


def _choose_starts(col, pool, pool_f, keep, started, rc):
    """A round's starts among ``keep`` by the critical-distance filters: ``(chosen, started)``.

    In ``keep``'s order (best score first), a point is chosen unless a better
    pool point, a solution found or a point already started from (this round's
    chosen included) lies within ``rc``, until the round's starts are all chosen
    (``ik._multistart_solves.pick_starts``, one compiled pass).
    """
    room = col.options.starts - len(col.records)
    if room <= 0 or not len(keep):
        return [], started
    # ``keep`` is a prefix of the pool sorted by score: every better pool point is in it.
    picked = pick_starts(pool[keep], pool_f[keep], col.found(), started, col.continuous, rc, room)
    chosen = keep[picked].tolist()
    return chosen, np.vstack([started, pool[chosen]]) if len(started) else pool[chosen]


def _finish(col, p, kind, seed, t0, sampled, reference):
    best = None
    if col.solutions:
        errs = [s.error_m for s in col.solutions]
        # Verified solutions all sit at f ~ 0 (to the paper's precision); the
        # global minimum is the smallest error, ties (within 1e-12 mm) broken
        # by the smallest joint displacement from the reference start.
        least = min(errs) + 1e-15
        tied = [i for i, e in enumerate(errs) if e <= least]
        if reference is not None and len(tied) > 1:
            d = joint_distance(col.model.arm, np.array([col.solutions[i].q for i in tied]), reference)
            best = col.solutions[tied[int(np.argmin(d))]]
        else:
            best = col.solutions[tied[0]]
    return MultiStartResult(
        target_m=p,
        kind=kind,
        solutions=col.solutions,
        starts=col.records,
        seed=seed,
        elapsed_s=time.perf_counter() - t0,
        best=best,
        sampled=sampled,
    )


def _latin_hypercube(rng, count, lo, hi):
    n = len(lo)
    u = (rng.permuted(np.tile(np.arange(count), (n, 1)), axis=1).T + rng.random((count, n))) / count
    return lo + u * (hi - lo)


def global_search(
    model: ArmModel,
    p_W_target,
    *,
    options: MultiStartOptions | None = None,
    seed: int = 0,
    q0: np.ndarray | None = None,
    score: Callable[[np.ndarray], np.ndarray] | None = None,
    accept: Callable | None = None,
    ik_options: IkOptions | None = None,
    local: Callable | None = None,
) -> MultiStartResult:
    """Global search with scatter-search trial points (Sect. 2.4.2, Table 7).

    Args:
        q0: The user's start point, solved first (default: the zero configuration).
        Others: as ``multistart``.

    Returns:
        The result; ``best`` is the global minimum found.
    """
    options = options or MultiStartOptions()
    t0 = time.perf_counter()
    arm = model.arm
    n = arm.num_positions
    p = np.asarray(p_W_target, dtype=float)
    score = score or _default_score(model, p)
    rng = np.random.default_rng(seed)
    col = Collector(model, p, options, seed, score, accept, ik_options, local)
    lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -math.pi)
    hi = np.where(np.isfinite(arm.q_upper), arm.q_upper, math.pi)
    x0 = np.zeros(n) if q0 is None else np.clip(np.asarray(q0, dtype=float), lo, hi)

    trial, trial_f = _scatter_trial_points(rng, options.trial_points, lo, hi, score)
    sampled = len(trial)

    basins: list[tuple[np.ndarray, float]] = []  # (solution q, radius)

    def run(x, fx):
        rec = col.solve(x, fx)
        if rec.solution >= 0:
            radius = options.basin_factor * float(joint_distance(arm, x, rec.q_end))
            basins.append((rec.q_end, max(radius, options.distinct_rad)))

    # Stage 1: the user's start point, then the best of the first stage-1 points.
    run(x0, float(score(x0[None])[0]))
    s1 = min(options.stage1_points, len(trial))
    best1 = int(np.argmin(trial_f[:s1]))
    threshold = float(trial_f[best1])
    if options.starts > 1:
        run(trial[best1], threshold)
    # Stage 2: the remaining trial points through the score and distance filters.
    _stage2(col, trial[s1:], trial_f[s1:], threshold, basins, run, t0)
    return _finish(col, p, "global", seed, t0, sampled, reference=x0)


def _scatter_trial_points(rng, count, lo, hi, score):
    """Scatter-search trial points and their scores: a diverse set, then combinations of its elite."""
    # Scatter search trial points: a diverse stratified set, then combinations
    # (x + r (y - x), r in (-0.5, 1.5)) of pairs from its best tenth.
    n_div = max(2, count // 2)
    div = _latin_hypercube(rng, n_div, lo, hi)
    f_div = score(div)
    elite = div[np.argsort(f_div, kind="stable")[: max(2, n_div // 10)]]
    n_comb = count - n_div
    i = rng.integers(0, len(elite), n_comb)
    j = (i + 1 + rng.integers(0, len(elite) - 1, n_comb)) % len(elite)
    r = rng.uniform(-0.5, 1.5, (n_comb, 1))
    comb = np.clip(elite[i] + r * (elite[j] - elite[i]), lo, hi)
    return np.vstack([div, comb]), np.concatenate([f_div, score(comb)])


def _stage2(col, trial, trial_f, threshold, basins, run, t0):
    """Global search stage 2: solve each trial point below the threshold and outside every basin."""
    options = col.options
    wait = 0
    in_basin = np.zeros(len(trial), dtype=bool)  # inside a basin found so far, per trial point
    marked = 0
    for k in range(len(trial)):
        if len(col.records) >= options.starts or time.perf_counter() - t0 > options.time_budget_s:
            break
        for q, rad in basins[marked:]:  # every trial point against each new basin, at once
            in_basin |= joint_distances(trial, q, col.continuous)[:, 0] < rad
        marked = len(basins)
        x, fx = trial[k], float(trial_f[k])
        if fx < threshold and not in_basin[k]:
            run(x, fx)
            threshold = fx
            wait = 0
        else:
            wait += 1
            if wait >= options.max_wait:
                threshold += options.threshold_factor * (1 + abs(threshold))
                wait = 0


def starts_sweep(
    model: ArmModel,
    p_W_target,
    counts: list[int],
    *,
    options: MultiStartOptions | None = None,
    seed: int = 0,
    ik_options: IkOptions | None = None,
    **hooks,
) -> dict[int, MultiStartResult]:
    """Multi-start with each number of starts in ``counts`` (Fig. 8); ``hooks``: ``score``, ``accept``, ``local``
    of :func:`multistart` (among obstacles)."""
    options = options or MultiStartOptions()
    return {
        k: multistart(
            model,
            p_W_target,
            options=dataclasses.replace(options, starts=k),
            seed=seed,
            ik_options=ik_options,
            **hooks,
        )
        for k in counts
    }
