"""``hyperik reach``: a reachability map of a scenario's workspace, on Dask, resumable.

``map_reach`` reads the scenario, lays the grid (``reach._grid``), cuts it into
chunks of points and runs them (``reach._engine``: serially, on a local
cluster or on an existing one); each chunk's rows (``reach._point``) land in
``<out>/chunks/chunk-<k>.parquet`` as it finishes.  ``read_map`` gives the
rows in point order; ``summarize`` counts them.  The pictures are
``reach._pictures``.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa

from drake_hyperik.reach._engine import Chunk, RunSummary, run_chunks
from drake_hyperik.reach._files import read_points, status_lines
from drake_hyperik.reach._grid import (
    Grid,
    ReachSettings,
    ScenarioSource,
    build_grid,
    default_region_mm,
)
from drake_hyperik.reach._point import (
    DIRECTIONS,
    FOCUS_GOALS,
    FOCUS_STARTS,
    LM_STARTS,
    ROLLS,
    STALL_ATTEMPTS,
    MapTask,
    prepare_chunk,
    solve_chunk,
)
from drake_hyperik.reach._rows import MAP_SCHEMA, STATUSES

FORMAT = "hyperik reach map 4"  # bumped when the rows or their meaning change (4: reasons count capped solves; clear LM answers tried first)


@dataclasses.dataclass(frozen=True)
class ReachJob:
    """A planned map: the scenario, the resolved settings (seed, region), the grid and its chunks."""

    source: ScenarioSource
    settings: ReachSettings
    grid: Grid
    chunks: list[Chunk]

    def manifest(self) -> dict:
        """The arguments the map depends on (a folder holds one map: see ``reach._files.check_manifest``).

        The scenario is recorded by name and text hash, not path, so a moved
        file resumes; workers and scheduler are not recorded (they do not
        change the rows).
        """
        s = self.settings
        assert s.region_mm is not None  # resolved by plan_map
        return {
            "format": FORMAT,
            "scenario": self.source.name,
            "scenario_sha256": self.source.sha256,
            "region_mm": list(s.region_mm),
            "step_mm": s.step_mm,
            "starts": s.starts,
            "seed": s.seed,
            "attempts": s.attempts,
            "chunk_points": s.chunk_points,
            "lm_starts_per_solution": LM_STARTS,
            "lm_directions": [DIRECTIONS, ROLLS, FOCUS_GOALS, FOCUS_STARTS],
            "fallback_stall_attempts": STALL_ATTEMPTS,
            "grid_shape": list(self.grid.shape),
            "points": self.grid.size,
        }


def plan_map(source: ScenarioSource, settings: ReachSettings | None = None) -> ReachJob:
    """Resolve the settings against the scenario (seed, default region) and cut the grid into chunks."""
    settings = settings or ReachSettings()
    sc = source.load()
    region = settings.region_mm or default_region_mm(sc.load_arm(), settings.step_mm)
    seed = sc.seed if settings.seed is None else settings.seed
    settings = dataclasses.replace(settings, region_mm=region, seed=seed)
    grid = build_grid(region, settings.step_mm)
    n = settings.chunk_points
    chunks = [
        Chunk(k, min(n, grid.size - start), MapTask(source, settings, grid, start, min(start + n, grid.size)))
        for k, start in enumerate(range(0, grid.size, n))
    ]
    return ReachJob(source, settings, grid, chunks)


def map_reach(
    source: ScenarioSource,
    settings: ReachSettings | None = None,
    *,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    max_chunks: int | None = None,
    progress: bool = True,
) -> tuple[ReachJob, RunSummary]:
    """Compute the map's missing chunks into ``out_dir`` (see ``engine.run_chunks`` for where)."""
    job = plan_map(source, settings)
    summary = run_chunks(
        job.chunks,
        solve_chunk,
        out_dir=out_dir,
        manifest=job.manifest(),
        schema=MAP_SCHEMA,
        prepare=prepare_chunk,
        workers=workers,
        scheduler=scheduler,
        max_chunks=max_chunks,
        progress=progress,
        label=f"reach {source.name}",
    )
    return job, summary


def read_map(out_dir: str | Path) -> pa.Table:
    """The finished rows of a map folder, in point order."""
    return read_points(out_dir, MAP_SCHEMA)


def summarize(table: pa.Table) -> str:
    """Counts of the rows by status, and the figures of the collision-free ones."""
    lines = status_lines(table, STATUSES)
    reach = sum(table.column("reachable").to_pylist())
    free = sum(table.column("collision_free").to_pylist())
    lines.append(f"  reachable (ignoring obstacles) {reach}, collision-free reachable {free}")
    stages = Counter(v for v in table.column("stage").to_pylist() if v)
    if stages:
        lines.append(
            "  best solution found by: "
            + ", ".join(f"{k} {v}" for k, v in sorted(stages.items()))
            + " (lm: the LM stage; lm_directions: pose LM along approach directions; clutter: the "
            "scenario's cluttered solve)"
        )
    sols = [
        v
        for v, ok in zip(table.column("n_solutions").to_pylist(), table.column("collision_free").to_pylist())
        if ok and v is not None
    ]
    if sols:
        lines.append(
            f"  distinct collision-free solutions per collision-free point: median {np.median(sols):g}, max {max(sols)}"
        )
    clr = [v for v in table.column("clearance_mm").to_pylist() if v is not None]
    if clr:
        lines.append(f"  best clearance (mm): min {min(clr):.3f}, median {np.median(clr):.3f}")
    return "\n".join(lines)
