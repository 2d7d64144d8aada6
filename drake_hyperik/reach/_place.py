"""``hyperik place SCENARIO --tasks TASKS.yaml``: where to put the arm's base, on the reach engine.

Candidate base poses X_WB (a position on a grid over ``--base-region-mm``,
and a yaw about the world's z from ``--yaw-deg``) are each scored by the
tasks they reach: every task point (with, when the task gives one, its
approach axis within ``approach_angle_deg``), collision free at the
scenario's clearance, every claim through ``ik._acceptance.accept``.

Design: a rigid motion of the base is the inverse motion of everything
else, so a candidate is solved as the scenario with the world re-expressed
in the base frame, X_BO = X_WB^-1 X_WO for every obstacle and
p_B = X_WB^-1 p_W, d_B = R_WB^T d_W for the tasks -- the arm itself is never
rebuilt, the paper's arm and a model arm alike.  The written best placement
is that scenario (obstacles and targets in the placed base's frame; its
description records X_WB), which ``hyperik run`` takes as it is.

Rows per candidate: ``reached`` tasks, the least clearance over them and
the joints of each; ranked by reached (most first), then least clearance
(largest first), then candidate index.  The tasks file: ``reach._place_tasks``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import time
from pathlib import Path
from typing import cast

import numpy as np
import pyarrow as pa
import yaml
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hyperik.errors import InputError
from drake_hyperik.reach._capability import PairSolver
from drake_hyperik.reach._engine import Chunk, RunSummary, run_chunks
from drake_hyperik.reach._files import read_chunks
from drake_hyperik.reach._grid import ScenarioSource, build_grid
from drake_hyperik.reach._place_tasks import TaskSet
from drake_hyperik.units import M_TO_MM, mm_to_m

PLACE_FORMAT = "hyperik place 1"
MAX_CANDIDATES = 1_000_000

PLACE_SCHEMA = pa.schema(
    [
        ("candidate", pa.int64()),  # index: positions x fastest, then yaw
        ("base_x_mm", pa.float64()),
        ("base_y_mm", pa.float64()),
        ("base_z_mm", pa.float64()),
        ("yaw_deg", pa.float64()),
        ("tasks", pa.int32()),
        ("reached", pa.int32()),  # tasks reached, verified collision free
        ("score", pa.float64()),  # reached / tasks
        ("least_clearance_mm", pa.float64()),  # least exact clearance over the reached tasks (null: none reached)
        ("tasks_reached", pa.list_(pa.int32())),  # indices into the tasks file
        ("q_rad", pa.list_(pa.list_(pa.float64()))),  # joints of each reached task
        ("clearance_mm", pa.list_(pa.float64())),  # of each reached task (null: no obstacles)
        ("seeds", pa.list_(pa.int64())),  # the seed of every task at this candidate
        ("status", pa.string()),  # ok or error
        ("reason", pa.string()),
        ("time_s", pa.float64()),
    ]
)


@dataclasses.dataclass(frozen=True)
class PlaceSettings:
    """The candidate base poses and how each is solved.

    Attributes:
        base_region_mm: ``(x0, x1, y0, y1, z0, z1)`` of the base positions (mm).
        step_mm: Their spacing (mm), > 0.
        yaw_deg: Base yaws about the world's z (deg), each tried at every position.
        seed: Seed of every random choice (default: the scenario's).
        attempts: SNOPT local solves per task when the cheap stage fails.
        chunk_candidates: Candidates per chunk (one Parquet file, one Dask task).
    """

    base_region_mm: tuple[float, float, float, float, float, float]
    step_mm: float
    yaw_deg: tuple[float, ...] = (0.0,)
    seed: int | None = None
    attempts: int = 2
    chunk_candidates: int = 4

    def __post_init__(self):
        r = self.base_region_mm
        if len(r) != 6 or not all(math.isfinite(v) for v in r):
            raise InputError("--base-region-mm", list(r), "needs six finite numbers: X0 X1 Y0 Y1 Z0 Z1 (mm)")
        for axis, lo, hi in zip("xyz", r[0::2], r[1::2]):
            if lo > hi:
                raise InputError("--base-region-mm", list(r), f"has {axis}0 = {lo:g} above {axis}1 = {hi:g}")
        if not (math.isfinite(self.step_mm) and self.step_mm > 0):
            raise InputError("--step-mm", self.step_mm, "must be > 0")
        if not self.yaw_deg or not all(math.isfinite(v) for v in self.yaw_deg):
            raise InputError("--yaw-deg", list(self.yaw_deg), "must be one or more finite angles (deg)")
        if len(set(self.yaw_deg)) != len(self.yaw_deg):
            raise InputError("--yaw-deg", list(self.yaw_deg), "repeats an angle")


def candidates(settings: PlaceSettings) -> np.ndarray:
    """The candidate poses, (C, 4): base x, y, z (mm) and yaw (deg); positions x fastest, then yaw."""
    grid = build_grid(settings.base_region_mm, settings.step_mm)
    pts = grid.points_mm()
    out = np.concatenate([np.column_stack([pts, np.full(len(pts), yaw)]) for yaw in settings.yaw_deg])
    if len(out) > MAX_CANDIDATES:
        raise InputError("--step-mm", settings.step_mm, f"gives {len(out):,} candidates, above {MAX_CANDIDATES:,}")
    return out


def _X_BW(base_mm, yaw_deg) -> tuple[np.ndarray, np.ndarray]:
    """(R_BW, p_BW_mm) of the inverse of X_WB = (Rz(yaw), base)."""
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    R_WB = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return R_WB.T, -R_WB.T @ np.asarray(base_mm, float)


def placed_scenario_text(source: ScenarioSource, tasks: TaskSet, base_mm, yaw_deg: float) -> str:
    """The scenario re-expressed in the frame of a base at ``base_mm`` with ``yaw_deg``: obstacles, targets.

    Model files are made absolute (the text may be written elsewhere).
    """
    R_BW, p_BW = _X_BW(base_mm, yaw_deg)
    raw = yaml.safe_load(source.text) or {}
    folder = Path(source.path).parent
    arm = dict(raw.get("arm") or {})
    if arm.get("model"):
        arm["model"] = str((folder / arm["model"]).resolve())
        if arm.get("package_paths"):
            arm["package_paths"] = {k: str((folder / v).resolve()) for k, v in arm["package_paths"].items()}
        raw["arm"] = arm
    obstacles = []
    for ob in raw.get("obstacles") or []:
        ob = dict(ob)
        p = R_BW @ np.asarray(ob.get("position_mm", [0.0, 0.0, 0.0]), float) + p_BW
        R = RotationMatrix(R_BW) @ RotationMatrix(RollPitchYaw(np.radians(ob.get("rpy_deg", [0.0, 0.0, 0.0]))))
        ob["position_mm"] = [round(float(v), 9) for v in p]
        ob["rpy_deg"] = [round(float(v), 9) for v in np.degrees(RollPitchYaw(R).vector())]
        obstacles.append(ob)
    raw["obstacles"] = obstacles
    raw["targets_mm"] = [[round(float(v), 9) for v in R_BW @ (np.asarray(p) * M_TO_MM) + p_BW] for p in tasks.points_m]
    raw.pop("paths", None)
    raw.pop("poses", None)
    raw.pop("expect", None)  # the declared outcomes were of the old targets
    raw["description"] = (
        f"{Path(source.path).stem} re-expressed in the frame B of the arm's base placed at "
        f"{[float(v) for v in base_mm]} mm with yaw {float(yaw_deg):g} deg about the world's z "
        f"(X_WB), by hyperik place with the tasks of {Path(tasks.file).name}: obstacles and "
        "targets are X_WB^-1 of the world's."
    )
    return yaml.safe_dump(raw, sort_keys=False)


@dataclasses.dataclass(frozen=True)
class PlaceTask:
    """One chunk: candidates ``start .. stop - 1`` of ``poses`` (x, y, z mm, yaw deg)."""

    source: ScenarioSource
    tasks: TaskSet
    poses: tuple[tuple[float, float, float, float], ...]
    start: int
    seed: int
    attempts: int
    lm_starts: int = 4
    rolls: int = 2


def _solve_candidate(task: PlaceTask, index: int, pose) -> dict:
    text = placed_scenario_text(task.source, task.tasks, pose[:3], pose[3])
    src = ScenarioSource(task.source.path, text, hashlib.sha256(text.encode()).hexdigest())
    R_BW, p_BW = _X_BW(pose[:3], pose[3])
    axes = [R_BW @ np.asarray(a) if a is not None else None for a in task.tasks.axes]
    with_axis = [i for i, a in enumerate(axes) if a is not None]
    directions = np.array([axes[i] for i in with_axis]) if with_axis else np.zeros((0, 3))
    solver = PairSolver(src, directions, task.tasks.approach_angle_rad, attempts=task.attempts)
    seeds = [int(v) for v in np.random.SeedSequence([task.seed, index]).generate_state(len(axes), dtype=np.uint32)]
    reached, qs, clearance = [], [], []
    for i, p_W in enumerate(task.tasks.points_m):
        p = mm_to_m(R_BW @ (np.asarray(p_W) * M_TO_MM) + p_BW)
        if solver.arm.distance_to_workspace_m(p) > 0 or solver.infeasibility(p):
            continue
        if axes[i] is None:
            q, figures, _ = solver.solve_position(p, seeds[i])
        else:
            j = with_axis.index(i)
            q, figures, _ = solver.cheap(p, j, [], seeds[i], starts=task.lm_starts, rolls=task.rolls)
            if q is None and task.attempts:
                q, figures, _ = solver.snopt(p, j, seeds[i])
        if q is None:
            continue
        assert figures is not None  # solve_position, cheap and snopt return figures with every q
        reached.append(i)
        qs.append([float(v) for v in q])
        d = figures.get("min_distance_mm")
        clearance.append(None if d is None else float(d))
    known = [c for c in clearance if c is not None]
    n = len(task.tasks.points_m)
    return {
        "base_x_mm": float(pose[0]),
        "base_y_mm": float(pose[1]),
        "base_z_mm": float(pose[2]),
        "yaw_deg": float(pose[3]),
        "tasks": n,
        "reached": len(reached),
        "score": len(reached) / n,
        "least_clearance_mm": min(known) if known else None,
        "tasks_reached": reached,
        "q_rad": qs,
        "clearance_mm": clearance,
        "seeds": seeds,
        "status": "ok",
        "reason": "",
    }


def solve_place_chunk(task: PlaceTask) -> list[dict]:
    """The rows of one chunk (the function Dask runs); a failing candidate is a row with status ``error``."""
    rows = []
    for k, pose in enumerate(task.poses):
        index = task.start + k
        t0 = time.perf_counter()
        try:
            row = _solve_candidate(task, index, pose)
        except Exception as e:  # noqa: BLE001 -- a bad candidate is a row, not a failed run
            row = {
                "base_x_mm": float(pose[0]),
                "base_y_mm": float(pose[1]),
                "base_z_mm": float(pose[2]),
                "yaw_deg": float(pose[3]),
                "tasks": len(task.tasks.points_m),
                "reached": 0,
                "score": 0.0,
                "least_clearance_mm": None,
                "tasks_reached": [],
                "q_rad": [],
                "clearance_mm": [],
                "seeds": [],
                "status": "error",
                "reason": f"{type(e).__name__}: {e}",
            }
        row["candidate"] = index
        row["time_s"] = time.perf_counter() - t0
        rows.append(row)
    return rows


def plan_place(source: ScenarioSource, tasks: TaskSet, settings: PlaceSettings) -> tuple[list[Chunk], dict]:
    """The chunks and the manifest of a placement search."""
    sc = source.load()
    seed = sc.seed if settings.seed is None else settings.seed
    poses = [cast("tuple[float, float, float, float]", tuple(float(v) for v in c)) for c in candidates(settings)]
    n = settings.chunk_candidates
    chunks = [
        Chunk(k, len(poses[s : s + n]), PlaceTask(source, tasks, tuple(poses[s : s + n]), s, seed, settings.attempts))
        for k, s in enumerate(range(0, len(poses), n))
    ]
    manifest = {
        "format": PLACE_FORMAT,
        "scenario": source.name,
        "scenario_sha256": source.sha256,
        "tasks": tasks.manifest(),
        "base_region_mm": list(settings.base_region_mm),
        "step_mm": settings.step_mm,
        "yaw_deg": list(settings.yaw_deg),
        "seed": seed,
        "attempts": settings.attempts,
        "chunk_candidates": n,
        "candidates": len(poses),
    }
    return chunks, manifest


def run_place(
    source: ScenarioSource,
    tasks: TaskSet,
    settings: PlaceSettings,
    *,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    max_chunks: int | None = None,
    progress: bool = True,
) -> tuple[dict, RunSummary]:
    """Score the candidates not yet on disk (see ``engine.run_chunks``); returns the manifest and the summary."""
    chunks, manifest = plan_place(source, tasks, settings)
    summary = run_chunks(
        chunks,
        solve_place_chunk,
        out_dir=out_dir,
        manifest=manifest,
        schema=PLACE_SCHEMA,
        workers=workers,
        scheduler=scheduler,
        max_chunks=max_chunks,
        progress=progress,
        label=f"place {source.name}",
    )
    return manifest, summary


def read_place(out_dir: str | Path) -> pa.Table:
    """The finished candidates of a placement folder, in candidate order."""
    table = read_chunks(out_dir, PLACE_SCHEMA)
    return table.take(np.argsort(table.column("candidate").to_numpy(), kind="stable"))


def ranked(table: pa.Table) -> list[dict]:
    """The candidates best first: most tasks reached, then the largest least clearance, then the index."""
    rows = table.to_pylist()
    return sorted(
        rows,
        key=lambda r: (
            -r["reached"],
            -(r["least_clearance_mm"] if r["least_clearance_mm"] is not None else -math.inf),
            r["candidate"],
        ),
    )


def ranking_table(rows: list[dict], top: int = 10) -> str:
    """The first ``top`` ranked candidates as a text table."""
    head = f"{'rank':>4} {'candidate':>9} {'base x,y,z (mm)':>24} {'yaw deg':>8} {'reached':>9} {'least clr mm':>12}"
    lines = [head, "-" * len(head)]
    for k, r in enumerate(rows[:top]):
        xyz = f"{r['base_x_mm']:g}, {r['base_y_mm']:g}, {r['base_z_mm']:g}"
        clr = r["least_clearance_mm"]
        lines.append(
            f"{k + 1:>4} {r['candidate']:>9} {xyz:>24} {r['yaw_deg']:>8g} {r['reached']:>4}/{r['tasks']:<4} "
            f"{clr if clr is not None else math.nan:>12.3f}"
        )
    return "\n".join(lines)


def write_best(source: ScenarioSource, tasks: TaskSet, best: dict, out_file: str | Path) -> Path:
    """The best placement as a scenario file (the world in the placed base's frame; see the module docstring).

    When every task has the same approach axis, the scenario holds it as
    ``solver.approach_axis`` (in the base frame) with the tasks' angle.
    """
    text = placed_scenario_text(
        source, tasks, (best["base_x_mm"], best["base_y_mm"], best["base_z_mm"]), best["yaw_deg"]
    )
    axes = set(tasks.axes)
    if len(axes) == 1 and None not in axes:
        raw = yaml.safe_load(text)
        R_BW, _ = _X_BW((0.0, 0.0, 0.0), best["yaw_deg"])
        solver = dict(raw.get("solver") or {})
        if solver.get("name") == "nelder-mead":
            solver["name"] = "snopt"
        solver["approach_axis"] = [round(float(v), 12) for v in R_BW @ np.asarray(next(iter(axes)))]
        solver["approach_angle_deg"] = math.degrees(tasks.approach_angle_rad)
        raw["solver"] = solver
        text = yaml.safe_dump(raw, sort_keys=False)
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(text)
    return out_file


def plot_place(table: pa.Table, out_file: str | Path, *, best: dict | None = None, title: str = "") -> Path:
    """The score over the base region: one x-y heat map per base height, the best yaw at each position."""
    from matplotlib.figure import Figure

    from drake_hyperik.report._plots import save_figure, subplots

    x, y, z = (table.column(f"base_{a}_mm").to_numpy() for a in "xyz")
    reached, n = table.column("reached").to_numpy(), table.column("tasks").to_numpy()
    levels = np.unique(z)
    fig, axes = subplots(Figure(figsize=(4.0 * len(levels), 3.6)), 1, len(levels), squeeze=False)
    for ax, level in zip(axes[0], levels):
        sel = np.isclose(z, level)
        u, v = np.unique(x[sel]), np.unique(y[sel])
        grid = np.full((len(u), len(v)), np.nan)
        for xi, yi, r, t in zip(x[sel], y[sel], reached[sel], n[sel]):
            i, j = np.searchsorted(u, xi), np.searchsorted(v, yi)
            grid[i, j] = np.nanmax([grid[i, j], r / t])
        step = float(np.min(np.diff(u))) if len(u) > 1 else (float(np.min(np.diff(v))) if len(v) > 1 else 1.0)
        extent = [u[0] - step / 2, u[-1] + step / 2, v[0] - step / 2, v[-1] + step / 2]
        im = ax.imshow(grid.T, origin="lower", extent=extent, cmap="viridis", vmin=0, vmax=1, interpolation="nearest")
        fig.colorbar(im, ax=ax, shrink=0.8, label="tasks reached (fraction, best yaw)")
        if best is not None and math.isclose(best["base_z_mm"], level):
            ax.plot([best["base_x_mm"]], [best["base_y_mm"]], marker="*", ms=14, color="tab:red", mec="w")
        ax.set_title(f"base z = {level:g} mm", fontsize=9)
        ax.set_xlabel("base x (mm)")
        ax.set_ylabel("base y (mm)")
        ax.set_aspect("equal")
    if title:
        fig.suptitle(title)
    return save_figure(fig, out_file)
