"""The ``hyperik reach`` and ``hyperik sweep`` commands: run, then print and draw.

``reach_main``: map a scenario (``reach._map``), then -- once every chunk is
on disk -- print the counts and write ``slices_z.png``, ``slices_y.png``
and ``map.html``
beside the chunks.  ``sweep_main``: run a sweep (``reach._sweep``) and print
its table.  A run stopped early (``max_chunks``) says how to resume.
"""

from __future__ import annotations

import os
from pathlib import Path

from drake_hyperik.reach._engine import RunSummary
from drake_hyperik.reach._grid import ReachSettings, scenario_source


def _report_run(s: RunSummary, out_dir: Path, command: str) -> None:
    load = f", load average {os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else ""
    print(
        f"{s.computed} chunk(s) computed ({s.where}), {s.skipped} already on disk; {s.rows_computed} rows in "
        f"{s.elapsed_s:.2f} s = {s.rows_per_s:.1f} rows/s (cluster start {s.cluster_start_s:.2f} s"
        + (f" and model build {s.prepare_s:.2f} s" if s.prepare_s else "")
        + f" apart){load}"
    )
    if not s.complete:
        print(
            f"stopped with {s.chunks - s.skipped - s.computed} of {s.chunks} chunks to go: run `{command}` "
            f"again to resume"
        )


def reach_main(
    scenario: str,
    *,
    step_mm: float = 10.0,
    region_mm=None,
    starts: int = 4,
    attempts: int = 10,
    chunk_points: int = 64,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    out: str | None = None,
    max_chunks: int | None = None,
    html: bool = True,
    capability=None,
    needles_at_mm=None,
) -> int:
    """``hyperik reach``: returns 0 when the map is complete, 1 when stopped early (resumable).

    With ``capability`` (a ``reach._capmap.CapabilitySettings``, from ``--directions``)
    the map is a capability map (``capability_main``).
    """
    if capability is not None:
        return capability_main(
            scenario,
            capability,
            step_mm=step_mm,
            region_mm=region_mm,
            chunk_points=chunk_points,
            seed=seed,
            workers=workers,
            scheduler=scheduler,
            out=out,
            max_chunks=max_chunks,
            html=html,
            needles_at_mm=needles_at_mm,
        )
    from drake_hyperik.reach._map import map_reach, read_map, summarize
    from drake_hyperik.reach._pictures import map_html, plot_slices
    from drake_hyperik.scene._obstacles import build_scene

    src = scenario_source(scenario)
    settings = ReachSettings(
        step_mm=step_mm,
        region_mm=tuple(region_mm) if region_mm else None,
        starts=starts,
        seed=seed,
        attempts=attempts,
        chunk_points=chunk_points,
    )
    out_dir = Path(out) if out else Path("out") / "reach" / src.name
    job, s = map_reach(src, settings, out_dir=out_dir, workers=workers, scheduler=scheduler, max_chunks=max_chunks)
    g = job.grid
    assert job.settings.region_mm is not None  # resolved by plan_map
    print(
        f"hyperik reach {src.name}: {g.size} points ({' x '.join(map(str, g.shape))}) at {g.origin_mm} mm + "
        f"{g.step_mm:g} mm steps, region {list(job.settings.region_mm)} mm, seed {job.settings.seed}, "
        f"{job.settings.starts} start(s), {len(job.chunks)} chunk(s) -> {out_dir / 'chunks'}"
    )
    _report_run(s, out_dir, "the same command")
    if not s.complete:
        return 1
    table = read_map(out_dir)
    print(summarize(table))
    sc = src.load()
    arm, scene = sc.load_arm(), build_scene(sc.obstacles)
    for axis in ("z", "y"):
        png = plot_slices(
            table, out_dir / f"slices_{axis}.png", arm=arm, scene=scene, axis=axis, title=f"{src.name}: reachability"
        )
        print(f"wrote {png}")
    if html:
        print(f"wrote {map_html(table, out_dir / 'map.html', arm=arm, scene=scene, step_mm=g.step_mm)}")
    return 0


def capability_main(
    scenario: str,
    capability,
    *,
    step_mm: float = 10.0,
    region_mm=None,
    chunk_points: int = 64,
    seed: int | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    out: str | None = None,
    max_chunks: int | None = None,
    html: bool = True,
    needles_at_mm=None,
) -> int:
    """``hyperik reach --directions N``: the capability map; 0 when complete, 1 when stopped early."""
    from drake_hyperik.reach._capmap import map_capability, read_capability, summarize_capability
    from drake_hyperik.reach._directions import read_directions
    from drake_hyperik.reach._pictures import capability_html, plot_index_slices
    from drake_hyperik.scene._obstacles import build_scene

    src = scenario_source(scenario)
    settings = ReachSettings(
        step_mm=step_mm, region_mm=tuple(region_mm) if region_mm else None, seed=seed, chunk_points=chunk_points
    )
    out_dir = Path(out) if out else Path("out") / "reach" / f"{src.name}-capability"
    job, s = map_capability(
        src, settings, capability, out_dir=out_dir, workers=workers, scheduler=scheduler, max_chunks=max_chunks
    )
    g, d = job.grid, capability.directions
    assert job.settings.region_mm is not None  # resolved by plan_capability
    cone = f" within {d.cone_half_angle_deg:g} deg of {list(d.cone_axis)}" if d.cone_axis else ""
    print(
        f"hyperik reach {src.name}: capability map, {g.size} points ({' x '.join(map(str, g.shape))}) x "
        f"{d.count} directions{cone} (tolerance {d.tolerance_deg:g} deg) = {g.size * d.count} pairs, "
        f"region {list(job.settings.region_mm)} mm, seed {job.settings.seed}, SNOPT attempts per pair "
        f"{capability.snopt_attempts}, {len(job.chunks)} chunk(s) -> {out_dir / 'chunks'}"
    )
    _report_run(s, out_dir, "the same command")
    if s.rows_computed:
        print(f"  = {s.rows_computed * d.count / s.elapsed_s:.1f} (point, direction) pairs/s")
    if not s.complete:
        return 1
    table = read_capability(out_dir)
    print(summarize_capability(table))
    print(f"directions table: {out_dir / 'directions.json'}")
    sc = job.source.load()
    arm, scene = sc.load_arm(), build_scene(sc.obstacles)
    for axis in ("z", "y"):
        png = plot_index_slices(
            table,
            out_dir / f"index_{axis}.png",
            arm=arm,
            scene=scene,
            axis=axis,
            title=f"{src.name}: reachability index ({d.count} directions)",
        )
        print(f"wrote {png}")
    if html:
        html_file = capability_html(
            table,
            out_dir / "map.html",
            arm=arm,
            scene=scene,
            step_mm=g.step_mm,
            directions=read_directions(out_dir),
            needles_at_mm=needles_at_mm,
        )
        print(f"wrote {html_file}")
    return 0


def place_main(
    scenario: str,
    *,
    tasks: str,
    base_region_mm,
    step_mm: float,
    yaw_deg=None,
    seed: int | None = None,
    attempts: int = 2,
    chunk_candidates: int = 4,
    workers: int | None = None,
    scheduler: str | None = None,
    out: str | None = None,
    max_chunks: int | None = None,
    top: int = 10,
) -> int:
    """``hyperik place``: rank base placements; 0 when complete, 1 when stopped early (resumable)."""
    from drake_hyperik.reach._place import (
        PlaceSettings,
        plot_place,
        ranked,
        ranking_table,
        read_place,
        run_place,
        write_best,
    )
    from drake_hyperik.reach._place_tasks import load_tasks

    src = scenario_source(scenario)
    task_set = load_tasks(tasks)
    settings = PlaceSettings(
        tuple(base_region_mm), step_mm, tuple(yaw_deg) if yaw_deg else (0.0,), seed, attempts, chunk_candidates
    )
    out_dir = Path(out) if out else Path("out") / "place" / src.name
    manifest, s = run_place(
        src, task_set, settings, out_dir=out_dir, workers=workers, scheduler=scheduler, max_chunks=max_chunks
    )
    n_axes = sum(a is not None for a in task_set.axes)
    print(
        f"hyperik place {src.name}: {manifest['candidates']} candidate base pose(s) over "
        f"{list(settings.base_region_mm)} mm at {step_mm:g} mm, yaw {list(settings.yaw_deg)} deg; "
        f"{len(task_set.points_m)} task(s) ({n_axes} with an approach axis, "
        f"{manifest['tasks']['approach_angle_deg']:g} deg), seed {manifest['seed']} -> {out_dir / 'chunks'}"
    )
    _report_run(s, out_dir, "the same command")
    if not s.complete:
        return 1
    table = read_place(out_dir)
    rows = ranked(table)
    print(ranking_table(rows, top))
    best = rows[0]
    scenario_file = write_best(src, task_set, best, out_dir / "best_placement.yaml")
    print(
        f"best: candidate {best['candidate']}, base at ({best['base_x_mm']:g}, {best['base_y_mm']:g}, "
        f"{best['base_z_mm']:g}) mm, yaw {best['yaw_deg']:g} deg: {best['reached']}/{best['tasks']} task(s)"
    )
    print(f"wrote {scenario_file} (run it: hyperik run {scenario_file})")
    print(f"wrote {plot_place(table, out_dir / 'place.png', best=best, title=f'{src.name}: base placement')}")
    return 0


def sweep_main(
    spec: str,
    *,
    out: str | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    max_chunks: int | None = None,
) -> int:
    """``hyperik sweep``: returns 0 when complete, 1 when stopped early (resumable)."""
    from drake_hyperik.reach._sweep import read_sweep, run_sweep, summary_table

    out_dir, s = run_sweep(spec, out_dir=out, workers=workers, scheduler=scheduler, max_chunks=max_chunks)
    print(f"hyperik sweep {Path(spec).name}: {s.chunks} cell(s) (scenario x method x seed) -> {out_dir / 'chunks'}")
    _report_run(s, out_dir, "the same command")
    if not s.complete:
        return 1
    print(summary_table(read_sweep(out_dir)))
    return 0
