"""``hyperik reach --directions N``: a capability map (reachability along N approach directions), resumable.

The same engine as ``reach._map``: the grid (``reach._grid``) cut into chunks of
points, each chunk's rows (``reach._capability``) in
``<out>/chunks/chunk-<k>.parquet`` as it finishes, serially or on Dask; the
directions table in ``<out>/directions.json``; ``manifest.json`` holds every
argument (the directions' settings included), so a re-run resumes and a
different map into the same folder is refused.

A row per point: ``reachability_index`` = reached / N (Zacharias' index),
``directions_reached`` indexing the table, and the verified joints of each.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from drake_hyperik.errors import InputError
from drake_hyperik.reach._capability import (
    CAPABILITY_SCHEMA,
    CAPABILITY_STATUSES,
    CapabilityTask,
    solve_capability_chunk,
)
from drake_hyperik.reach._directions import DirectionSettings, directions_json
from drake_hyperik.reach._engine import Chunk, RunSummary, run_chunks
from drake_hyperik.reach._files import read_points, status_lines
from drake_hyperik.reach._grid import Grid, ReachSettings, ScenarioSource, build_grid, default_region_mm

CAPABILITY_FORMAT = "hyperik capability map 1"


@dataclasses.dataclass(frozen=True)
class CapabilitySettings:
    """How each (point, direction) pair is solved.

    Attributes:
        directions: The approach directions (``reach._directions``).
        snopt_attempts: SNOPT local solves with the approach constraint per
            pair when the cheap stage fails (``--snopt-attempts``; 0: the cheap stage only).
        lm_starts: Starts of the cheap LM stage per pair, warm ones first (``--lm-starts``).
        rolls: Rolls of the tool about the direction per start (``--rolls``).
        snopt_iterations: Major-iteration cap of each SNOPT solve
            (``--snopt-iterations``): a start that leads nowhere is dropped early.
    """

    directions: DirectionSettings
    snopt_attempts: int = 1
    lm_starts: int = 4
    rolls: int = 2
    snopt_iterations: int = 100

    def __post_init__(self):
        for flag, name, low, high in (
            ("--snopt-attempts", "snopt_attempts", 0, 1000),
            ("--lm-starts", "lm_starts", 1, 1000),
            ("--rolls", "rolls", 1, 64),
            ("--snopt-iterations", "snopt_iterations", 1, 100_000),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
                raise InputError(flag, v, f"must be an integer in [{low}, {high}]")


def with_tool_axis(source: ScenarioSource, tool_axis) -> ScenarioSource:
    """``source`` with its ``arm.tool_axis`` set (a model arm only; the paper's arm's is its last link, x).

    Raises:
        InputError: a tool axis other than x asked of the paper's arm.
    """
    if tool_axis is None:
        return source
    import hashlib

    raw = yaml.safe_load(source.text) or {}
    arm = dict(raw.get("arm") or {})
    if not arm.get("model"):
        if np.allclose(tool_axis, (1.0, 0.0, 0.0)):
            return source
        raise InputError(
            "--tool-axis",
            list(tool_axis),
            "needs a model arm (arm.model): the paper's arm's tool axis is its last link, x in the tool frame",
            file=source.path,
        )
    arm["tool_axis"] = [float(v) for v in tool_axis]
    raw["arm"] = arm
    text = yaml.safe_dump(raw, sort_keys=False)
    return ScenarioSource(source.path, text, hashlib.sha256(text.encode()).hexdigest())


@dataclasses.dataclass(frozen=True)
class CapabilityJob:
    """A planned capability map: the scenario, the resolved settings, the grid and its chunks."""

    source: ScenarioSource
    settings: ReachSettings
    capability: CapabilitySettings
    grid: Grid
    chunks: list[Chunk]

    def manifest(self) -> dict:
        """The arguments the map depends on (see ``reach._files.check_manifest``)."""
        s, c = self.settings, self.capability
        assert s.region_mm is not None  # resolved by plan_capability
        return {
            "format": CAPABILITY_FORMAT,
            "scenario": self.source.name,
            "scenario_sha256": self.source.sha256,
            "region_mm": list(s.region_mm),
            "step_mm": s.step_mm,
            "seed": s.seed,
            "chunk_points": s.chunk_points,
            "directions": c.directions.manifest(),
            "snopt_attempts": c.snopt_attempts,
            "snopt_iterations": c.snopt_iterations,
            "lm_starts": c.lm_starts,
            "rolls": c.rolls,
            "grid_shape": list(self.grid.shape),
            "points": self.grid.size,
        }


def plan_capability(source: ScenarioSource, settings: ReachSettings, capability: CapabilitySettings) -> CapabilityJob:
    """Resolve the settings against the scenario (seed, default region, tool axis) and cut the grid into chunks."""
    source = with_tool_axis(source, capability.directions.tool_axis)
    sc = source.load()
    region = settings.region_mm or default_region_mm(sc.load_arm(), settings.step_mm)
    seed = sc.seed if settings.seed is None else settings.seed
    settings = dataclasses.replace(settings, region_mm=region, seed=seed)
    grid = build_grid(region, settings.step_mm)
    n = settings.chunk_points
    chunks = []
    for k, start in enumerate(range(0, grid.size, n)):
        stop = min(start + n, grid.size)
        task = CapabilityTask(
            source,
            capability.directions,
            seed,
            capability.snopt_attempts,
            capability.lm_starts,
            capability.rolls,
            grid,
            start,
            stop,
            capability.snopt_iterations,
        )
        chunks.append(Chunk(k, stop - start, task))
    return CapabilityJob(source, settings, capability, grid, chunks)


def map_capability(
    source: ScenarioSource,
    settings: ReachSettings,
    capability: CapabilitySettings,
    *,
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    max_chunks: int | None = None,
    progress: bool = True,
) -> tuple[CapabilityJob, RunSummary]:
    """Compute the map's missing chunks into ``out_dir``; the directions table beside them."""
    job = plan_capability(source, settings, capability)
    summary = run_chunks(
        job.chunks,
        solve_capability_chunk,
        out_dir=out_dir,
        manifest=job.manifest(),
        schema=CAPABILITY_SCHEMA,
        workers=workers,
        scheduler=scheduler,
        max_chunks=max_chunks,
        progress=progress,
        label=f"capability {source.name}",
    )
    directions_json(capability.directions, out_dir)
    return job, summary


def read_capability(out_dir: str | Path) -> pa.Table:
    """The finished rows of a capability map folder, in point order."""
    return read_points(out_dir, CAPABILITY_SCHEMA)


def summarize_capability(table: pa.Table) -> str:
    """Counts by status, the reachability index, pairs reached and by which stage."""
    lines = status_lines(table, CAPABILITY_STATUSES)
    index = table.column("reachability_index").to_numpy()
    inside = np.array([s in ("solved", "not_reached") for s in table.column("status").to_pylist()])
    if inside.any():
        lines.append(
            f"  reachability index over the {int(inside.sum())} solvable points: mean "
            f"{index[inside].mean():.3f}, median {np.median(index[inside]):.3f}, "
            f"{int(np.sum(index >= 1.0))} point(s) reached along every direction"
        )
    stages = Counter(s for row in table.column("stage").to_pylist() for s in row)
    pairs = int(np.sum(table.column("directions").to_numpy()))
    lines.append(
        f"  pairs reached {sum(stages.values())} of {pairs} (LM {stages.get('lm', 0)}, "
        f"SNOPT {stages.get('snopt', 0)}); local solves: LM "
        f"{int(np.sum(table.column('lm_solves').to_numpy()))}, SNOPT "
        f"{int(np.sum(table.column('snopt_solves').to_numpy()))}"
    )
    clr = [v for row in table.column("clearance_mm").to_pylist() for v in row if v is not None]
    if clr:
        lines.append(f"  clearance of the reached pairs (mm): min {min(clr):.3f}, median {np.median(clr):.3f}")
    return "\n".join(lines)
