"""``hyperik bench reach``: points per second of a map, serially and with 1 and 2 local Dask workers.

A small grid of a cluttered paper scene -- a sub-map of the target's map
(245 points, all inside the reach ball, none blocked) -- is mapped into fresh folders, each run twice and the faster
kept: in this process without Dask, then on a ``LocalCluster`` of 1 and of 2
worker processes.  Printed per run: the cluster's start time (the workers'
imports included), the models' build (once per process, on every worker at
once, before the clock: ``reach._point.prepare_chunk``), the map's wall time
(first submission to last chunk on disk: the points, Dask and the Parquet
writes), points per second over it and per worker, and the workers' busy
fraction (the points' own solve times over wall time x workers).  Then the
target line (>= 1000 points/s per worker), where the serial run's time went
by stage, a scaling estimate computed from those figures (Amdahl's law
through the 2-worker speed-up), printed as the calculation, and whether the
maps agree row for row (timings apart).  Then the target's whole map (the
scene's default region, 3179 points, half of them beyond reach, a few only
the cluttered fallback decides) once serially, with its time by status,
and once on 1 and on 2 workers, with the time outside the points' own solves per chunk (wall time x
workers minus the sum of the points' times: the Parquet writes and Dask) (``bench_full_map``).  Then the capability map's (point,
direction) pairs per second (``bench_capability``).
"""

from __future__ import annotations

import os
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np

from drake_hyperik.bench._targets import Target, print_targets
from drake_hyperik.reach._grid import ReachSettings, scenario_source
from drake_hyperik.reach._map import map_reach, read_map
from drake_hyperik.reach._point import LM_STARTS, clear_cache, point_solver

BENCH_SCENE = "fig13_mixed"
BENCH_SETTINGS = ReachSettings(
    step_mm=10.0, region_mm=(-30.0, 30.0, -30.0, 30.0, 10.0, 50.0), starts=2, chunk_points=64
)
POINTS_TARGET = 1000.0  # points/s per worker (issue 16)


def bench_reach(*, seed: int = 0, repeats: int = 2) -> int:
    """Run the benchmark (each run ``repeats`` times, the fastest kept); 0 when all maps agree row for row."""
    from dataclasses import replace

    src = scenario_source(BENCH_SCENE)
    settings = replace(BENCH_SETTINGS, seed=seed)
    assert settings.region_mm is not None  # BENCH_SETTINGS sets it
    runs = []
    print(
        f"hyperik bench reach: {BENCH_SCENE}, a sub-map (region {list(settings.region_mm)} mm; the target's whole "
        f"map is timed after, serially and on 1 and 2 workers), step {settings.step_mm:g} mm, "
        f"{settings.starts} multi-start starts per point ({LM_STARTS * (1 + settings.starts)} LM starts), "
        f"{settings.chunk_points} points per chunk, seed {seed}; {os.cpu_count()} CPU(s), load average "
        f"{os.getloadavg()[0]:.1f} before the runs"
    )
    head = (
        f"{'run':<22} {'cluster start s':>15} {'model build s':>13} {'map wall s':>10} {'points/s':>9} "
        f"{'per worker':>10} {'busy':>6}"
    )
    print(head)
    print("-" * len(head))
    seconds: dict[str, float] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, workers in (("serial (no Dask)", 0), ("Dask, 1 worker", 1), ("Dask, 2 workers", 2)):
            best = None
            for k in range(repeats):  # the fastest of the repeats: other load on the machine only slows
                out = Path(tmp) / f"w{workers}-{k}"
                clear_cache()  # every serial run builds its models, as every worker does
                _, s = map_reach(src, settings, out_dir=out, workers=workers, progress=False)
                table = read_map(out)
                busy = float(np.sum(table.column("time_s").to_numpy())) / (s.elapsed_s * max(workers, 1))
                print(
                    f"{label + f' #{k + 1}':<22} {s.cluster_start_s:>15.2f} {s.prepare_s:>13.2f} "
                    f"{s.elapsed_s:>10.2f} {s.rows_per_s:>9.1f} {s.rows_per_s / max(workers, 1):>10.1f} "
                    f"{busy:>6.0%}"
                )
                if workers == 0 and (best is None or s.rows_per_s > best[2].rows_per_s):
                    seconds = dict(point_solver(src, attempts=settings.attempts, starts=settings.starts).seconds)
                if best is None or s.rows_per_s > best[2].rows_per_s:
                    best = (label, workers, s, table.drop_columns(["time_s"]))
            assert best is not None  # repeats >= 1
            runs.append(best)
    print(f"load average after the runs: {os.getloadavg()[0]:.1f} (other processes share the CPUs)")
    n = runs[0][2].rows_computed
    r0, r1, r2 = (r[2].rows_per_s for r in runs)
    s2 = r2 / r1
    print("-" * len(head))
    print(
        f"fastest of {repeats} per run: serial {r0:.1f}, 1 worker {r1:.1f}, 2 workers {r2:.1f} points/s "
        f"({r2 / 2:.1f} per worker), over the map's wall time; the models' build is apart (once per worker)."
    )
    table = runs[0][3]
    print(
        f"the map: {n} points, "
        + ", ".join(f"{k} {v}" for k, v in sorted(Counter(table.column("status").to_pylist()).items()))
        + "; distinct verified solutions per solved point: "
        + ", ".join(
            f"{k}: {v}"
            for k, v in sorted(
                Counter(
                    v
                    for v, ok in zip(
                        table.column("n_solutions").to_pylist(), table.column("collision_free").to_pylist()
                    )
                    if ok
                ).items()
            )
        )
        + "; found by "
        + ", ".join(f"{k} {v}" for k, v in sorted(Counter(v for v in table.column("stage").to_pylist() if v).items()))
    )
    print_targets(
        [
            Target(
                f"reach map ({BENCH_SCENE}, {settings.step_mm:g} mm, {settings.starts} starts) >= "
                f"{POINTS_TARGET:g} points/s per worker, 1 worker",
                r1 >= POINTS_TARGET,
                f"{r1:.0f} points/s (serial, no Dask: {r0:.0f})",
            ),
            Target(
                f"the same, 2 workers on {os.cpu_count()} shared CPU(s)",
                r2 / 2 >= POINTS_TARGET,
                f"{r2 / 2:.0f} points/s per worker ({r2:.0f} in all)",
            ),
        ]
    )
    total = sum(seconds.values())
    if total > 0:
        print(
            "where the fastest serial run's time went (s): "
            + ", ".join(f"{k} {v:.3f}" for k, v in seconds.items())
            + " -- lm = the compiled LM calls, screen = HasCollisions, accept = the one acceptance (Drake FK, "
            "limits, exact SceneGraph distances), lm_directions = the pose-LM stage, fallback = the cluttered "
            "solve (SNOPT); the rest of the map's wall time Python bookkeeping and the Parquet writes"
        )
    print(f"Dask overhead with 1 worker: {r1:.1f} / {r0:.1f} = {r1 / r0:.2f} of the serial rate.")
    print(f"speed-up of 2 workers over 1: S2 = {r2:.1f} / {r1:.1f} = {s2:.2f} (efficiency S2 / 2 = {s2 / 2:.0%}).")
    if s2 >= 2:
        print("S2 >= 2 is more than 2 workers can give: the 1-worker run was slowed by other load; f clipped to 0.")
    f = min(max(2 / s2 - 1, 0.0), 1.0)
    print(f"Amdahl's law S(n) = 1 / (f + (1 - f) / n) through S2: serial fraction f = 2 / S2 - 1 = {f:.3f}.")
    est = ", ".join(f"S({k}) = {1 / (f + (1 - f) / k):.2f}" for k in (4, 8, 16))
    print(
        f"estimate (not measured; assumes a free core per worker and the same grid): {est}"
        + (f"; at most 1 / f = {1 / f:.1f}" if f > 0 else "")
    )
    same = all(r[3].equals(runs[0][3]) for r in runs[1:])
    print(f"the three maps agree row for row (timings apart): {'yes' if same else 'NO'}")
    same_full = bench_full_map(seed=seed)
    same_capability = bench_capability(seed=seed, repeats=repeats)
    return 0 if same and same_full and same_capability else 1


def bench_full_map(*, seed: int = 0) -> bool:
    """The target's own map -- the scene's whole default region at the bench's step and starts -- once serially
    (its time by status), then once on 1 and on 2 local Dask workers; True when the three maps agree row for row."""
    from dataclasses import replace

    src = scenario_source(BENCH_SCENE)
    settings = replace(BENCH_SETTINGS, region_mm=None, seed=seed)
    tables, rates, walls, busy = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (0, 1, 2):
            clear_cache()
            job, s = map_reach(src, settings, out_dir=Path(tmp) / f"full{workers}", workers=workers, progress=False)
            table = read_map(Path(tmp) / f"full{workers}")
            tables.append(table.drop_columns(["time_s"]))
            rates.append(s.rows_per_s)
            walls.append(s.elapsed_s)
            busy.append(float(np.sum(table.column("time_s").to_numpy())))
            if workers == 0:
                solver = point_solver(src, attempts=settings.attempts, starts=settings.starts)
                serial, seconds, counts = (table, s), dict(solver.seconds), dict(solver.counts)
    table, s = serial
    status, t = table.column("status").to_pylist(), table.column("time_s").to_numpy()
    by = {k: float(sum(x for x, st in zip(t, status) if st == k)) for k in sorted(set(status))}
    assert job.settings.region_mm is not None  # resolved by plan_map
    print(
        f"the target's whole map ({BENCH_SCENE}, default region {list(job.settings.region_mm)} mm, "
        f"{settings.step_mm:g} mm, {settings.starts} starts), serial, no Dask: {s.rows_computed} points in "
        f"{s.elapsed_s:.2f} s = {s.rows_per_s:.1f} points/s (model build {s.prepare_s:.2f} s apart); "
        + ", ".join(f"{k} {status.count(k)} ({by[k]:.2f} s)" for k in by)
        + f"; the fallback (the cluttered SNOPT solve) {seconds['fallback']:.2f} s of it: {counts['points']} points, "
        f"{counts['solves']} SNOPT solves, {counts['at_cap']} of them stopped at the iteration cap"
    )
    same = all(tb.equals(tables[0]) for tb in tables[1:])
    print(
        f"the whole map on Dask ({settings.chunk_points} points per chunk, {len(job.chunks)} chunks; once each): "
        f"1 worker {rates[1]:.1f}, 2 workers {rates[2]:.1f} points/s ({rates[2] / 2:.1f} per worker); "
        f"the three whole maps agree row for row (timings apart): {'yes' if same else 'NO'}"
    )
    n, outside = len(job.chunks), [w * max(k, 1) - b for k, w, b in zip((0, 1, 2), walls, busy)]
    print(
        f"time outside the points' own solves, per chunk ((wall x workers - sum of time_s) / {n} chunks; the "
        f"Parquet writes, Dask): serial {1e3 * outside[0] / n:.1f} ms, 1 worker {1e3 * outside[1] / n:.1f} ms, "
        f"2 workers {1e3 * outside[2] / n:.1f} ms; the points' own solve times (sum of time_s): serial {busy[0]:.2f} s, "
        f"1 worker {busy[1]:.2f} s, 2 workers {busy[2]:.2f} s"
    )
    print_targets(
        [
            Target(
                f"the target's whole map >= {POINTS_TARGET:g} points/s per worker, 1 worker",
                rates[1] >= POINTS_TARGET,
                f"{rates[1]:.0f} points/s (serial, no Dask: {rates[0]:.0f})",
            ),
            Target(
                f"the target's whole map, 2 workers on {os.cpu_count()} shared CPU(s)",
                rates[2] / 2 >= POINTS_TARGET,
                f"{rates[2] / 2:.0f} points/s per worker ({rates[2]:.0f} in all)",
            ),
        ]
    )
    return same


CAPABILITY_SETTINGS = ReachSettings(
    step_mm=7.5, region_mm=(-30.0, 30.0, -30.0, 30.0, 10.0, 47.5), starts=0, chunk_points=16
)
CAPABILITY_DIRECTIONS = 26
CAPABILITY_TOLERANCE_DEG = 10.0


def bench_capability(*, seed: int = 0, repeats: int = 2, snopt_points: int = 49) -> bool:
    """The capability map's (point, direction) pairs per second; True when the maps agree row for row.

    The same 245 points as the points benchmark x 26 directions (tolerance
    10 deg): the cheap LM stage alone (``--snopt-attempts 0``) serially and
    on 1 and 2 workers, then -- serially, on the plane z = 30 mm (49 points)
    -- with the SNOPT fallback (1 attempt per pair), and where the time went.
    """
    from dataclasses import replace

    from drake_hyperik.reach._capability import clear_pair_cache, pair_solver
    from drake_hyperik.reach._capmap import CapabilitySettings, map_capability, plan_capability, read_capability
    from drake_hyperik.reach._directions import DirectionSettings

    src = scenario_source(BENCH_SCENE)
    settings = replace(CAPABILITY_SETTINGS, seed=seed)
    assert settings.region_mm is not None  # CAPABILITY_SETTINGS sets it
    directions = DirectionSettings(CAPABILITY_DIRECTIONS, CAPABILITY_TOLERANCE_DEG)
    cheap = CapabilitySettings(directions, snopt_attempts=0)
    print()
    g = plan_capability(src, settings, cheap).grid
    print(
        f"capability map (hyperik reach --directions {directions.count}): {BENCH_SCENE}, region "
        f"{list(settings.region_mm)} mm at {settings.step_mm:g} mm = {g.size} points x {directions.count} directions "
        f"(tolerance {directions.tolerance_deg:g} deg) = {g.size * directions.count} pairs, {cheap.lm_starts} LM "
        f"starts x {cheap.rolls} rolls per pair, {settings.chunk_points} points per chunk"
    )
    print(
        "pairs/s: over the map's wall time (model builds, Dask included); per worker busy: over the points' own "
        "solve times (sum of time_s / workers)"
    )
    head = f"{'run':<36} {'map wall s':>10} {'pairs/s':>9} {'per worker':>10} {'per worker busy':>15} {'reached':>8}"
    print(head)
    print("-" * len(head))
    tables, rates, busies, seconds = [], [], [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, workers in (
            ("LM stage only, serial (no Dask)", 0),
            ("LM stage only, Dask 1 worker", 1),
            ("LM stage only, Dask 2 workers", 2),
        ):
            best = None
            for k in range(repeats):
                out = Path(tmp) / f"c{workers}-{k}"
                clear_pair_cache()
                job, s = map_capability(src, settings, cheap, out_dir=out, workers=workers, progress=False)
                table = read_capability(out)
                pairs = s.rows_computed * directions.count
                rate = pairs / s.elapsed_s
                busy = pairs / float(np.sum(table.column("time_s").to_numpy()))
                reached = sum(len(v) for v in table.column("directions_reached").to_pylist())
                print(
                    f"{label + f' #{k + 1}':<36} {s.elapsed_s:>10.2f} {rate:>9.0f} {rate / max(workers, 1):>10.0f} "
                    f"{busy:>15.0f} {reached:>8}"
                )
                if workers == 0 and k == 0:
                    seconds = dict(pair_solver(job.source, directions, attempts=0).seconds)
                if best is None or rate > best[0]:
                    best = (rate, table.drop_columns(["time_s"]), busy)
            assert best is not None  # repeats >= 1
            rates.append(best[0])
            busies.append(best[2])
            tables.append(best[1])
        full = CapabilitySettings(directions, snopt_attempts=1)
        plane = replace(
            settings,
            region_mm=(
                settings.region_mm[0],
                settings.region_mm[1],
                settings.region_mm[2],
                settings.region_mm[3],
                30.0,
                30.0,
            ),
        )
        clear_pair_cache()
        out = Path(tmp) / "snopt"
        job2, s2 = map_capability(src, plane, full, out_dir=out, workers=0, progress=False)
        t2 = read_capability(out)
        solver2 = pair_solver(job2.source, directions, attempts=1, snopt_iterations=full.snopt_iterations)
        pairs2 = s2.rows_computed * directions.count
        stages = [st for row in t2.column("stage").to_pylist() for st in row]
        busy2 = pairs2 / float(np.sum(t2.column("time_s").to_numpy()))
        print(
            f"{'LM + SNOPT fallback, serial, z = 30':<36} {s2.elapsed_s:>10.2f} {pairs2 / s2.elapsed_s:>9.0f} "
            f"{pairs2 / s2.elapsed_s:>10.0f} {busy2:>15.0f} {len(stages):>8}"
        )
    print("-" * len(head))
    r0, r1, r2 = rates
    b0, b1, b2 = busies
    print(
        f"LM stage: serial {r0:.0f}, 1 worker {r1:.0f}, 2 workers {r2:.0f} pairs/s over the wall time "
        f"({r2 / 2:.0f} per worker); busy per worker: serial {b0:.0f}, 1 worker {b1:.0f}, 2 workers {b2:.0f}."
    )
    verdict = lambda r: "met" if r >= 2000 else "missed"  # noqa: E731
    print(
        f"target >= 2000 verified pairs/s per worker (LM stage): serial {verdict(r0)} ({r0:.0f}), 1 worker "
        f"{verdict(r1)} ({r1:.0f}), 2 workers {verdict(r2 / 2)} ({r2 / 2:.0f} per worker over the wall time, "
        f"{b2:.0f} busy); with the SNOPT fallback {verdict(pairs2 / s2.elapsed_s)} ({pairs2 / s2.elapsed_s:.0f})."
    )
    total = sum(seconds.values())
    if total > 0:
        print(
            "where the serial LM-stage run's time went (s, this process): "
            + ", ".join(f"{k} {v:.2f}" for k, v in seconds.items() if v)
            + " -- screen = HasCollisions + exact "
            "distances of converged LM answers, accept = the one acceptance (Drake FK, approach, limits); the rest "
            "Python bookkeeping"
        )
    sn = solver2.seconds
    print(
        f"with the SNOPT fallback (z = 30 mm plane, {pairs2} pairs): {stages.count('snopt')} pairs reached by "
        f"SNOPT, {stages.count('lm')} by LM; SNOPT (at most {full.snopt_iterations} major iterations) "
        f"{sn['snopt']:.2f} s in "
        f"{int(sum(t2.column('snopt_solves').to_numpy()))} solves, building its {solver2.problems_built} "
        f"per-direction problems {sn['snopt_build']:.2f} s, LM {sn['lm']:.2f} s"
    )
    same = all(t.equals(tables[0]) for t in tables[1:])
    print(f"the three LM-stage maps agree row for row (timings apart): {'yes' if same else 'NO'}")
    return same
