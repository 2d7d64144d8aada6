"""``hyperik bench reach``: points per second of a map, serially and with 1 and 2 local Dask workers.

The same small grid of a cluttered paper scene (245 points) is mapped into
fresh folders, each run twice and the faster kept: in this process without
Dask, then on a ``LocalCluster`` of 1 and of 2 worker processes.  Printed
per run: the cluster's start time (apart; the workers' imports included),
the map's wall time (first submission to last chunk on disk, the workers'
model builds included), points per second, and the workers' busy fraction
(the points' own solve times over wall time x workers).  Then a scaling
estimate computed from those figures (Amdahl's law through the 2-worker
speed-up), printed as the calculation, and whether the maps agree row for
row (timings apart).
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from drake_hyperik.reach.grid import ReachSettings, scenario_source
from drake_hyperik.reach.map import map_reach, read_map
from drake_hyperik.reach.point import clear_cache

__all__ = ["BENCH_SCENE", "BENCH_SETTINGS", "bench_reach"]

BENCH_SCENE = "fig13_mixed"
BENCH_SETTINGS = ReachSettings(step_mm=10.0, region_mm=(-30.0, 30.0, -30.0, 30.0, 10.0, 50.0), starts=2,
                               chunk_points=16)


def bench_reach(*, seed: int = 0, repeats: int = 2) -> int:
    """Run the benchmark (each run ``repeats`` times, the fastest kept); 0 when all maps agree row for row."""
    from dataclasses import replace

    src = scenario_source(BENCH_SCENE)
    settings = replace(BENCH_SETTINGS, seed=seed)
    runs = []
    print(f"hyperik bench reach: {BENCH_SCENE}, region {list(settings.region_mm)} mm, step {settings.step_mm:g} mm, "
          f"{settings.starts} multi-start starts per point, {settings.chunk_points} points per chunk, seed {seed}; "
          f"{os.cpu_count()} CPU(s), load average {os.getloadavg()[0]:.1f} before the runs")
    head = f"{'run':<22} {'cluster start s':>15} {'map wall s':>10} {'points/s':>9} {'busy':>6}"
    print(head)
    print("-" * len(head))
    with tempfile.TemporaryDirectory() as tmp:
        for label, workers in (("serial (no Dask)", 0), ("Dask, 1 worker", 1), ("Dask, 2 workers", 2)):
            best = None
            for k in range(repeats):  # the fastest of the repeats: other load on the machine only slows
                out = Path(tmp) / f"w{workers}-{k}"
                clear_cache()  # every serial run builds its models, as every worker does
                _, s = map_reach(src, settings, out_dir=out, workers=workers, progress=False)
                table = read_map(out)
                busy = float(np.sum(table.column("time_s").to_numpy())) / (s.elapsed_s * max(workers, 1))
                print(f"{label + f' #{k + 1}':<22} {s.cluster_start_s:>15.2f} {s.elapsed_s:>10.2f} "
                      f"{s.rows_per_s:>9.1f} {busy:>6.0%}")
                if best is None or s.rows_per_s > best[2].rows_per_s:
                    best = (label, workers, s, table.drop_columns(["time_s"]))
            runs.append(best)
    print(f"load average after the runs: {os.getloadavg()[0]:.1f} (other processes share the CPUs)")
    n = runs[0][2].rows_computed
    r0, r1, r2 = (r[2].rows_per_s for r in runs)
    s2 = r2 / r1
    print("-" * len(head))
    print(f"fastest of {repeats} per run: serial {r0:.1f}, 1 worker {r1:.1f}, 2 workers {r2:.1f} points/s.")
    print(f"{n} points per run.  Dask overhead with 1 worker: {r1:.1f} / {r0:.1f} = {r1 / r0:.2f} of the serial rate.")
    print(f"speed-up of 2 workers over 1: S2 = {r2:.1f} / {r1:.1f} = {s2:.2f} (efficiency S2 / 2 = {s2 / 2:.0%}).")
    if s2 >= 2:
        print("S2 >= 2 is more than 2 workers can give: the 1-worker run was slowed by other load; f clipped to 0.")
    f = min(max(2 / s2 - 1, 0.0), 1.0)
    print(f"Amdahl's law S(n) = 1 / (f + (1 - f) / n) through S2: serial fraction f = 2 / S2 - 1 = {f:.3f}.")
    est = ", ".join(f"S({k}) = {1 / (f + (1 - f) / k):.2f}" for k in (4, 8, 16))
    print(f"estimate (not measured; assumes a free core per worker and the same grid): {est}"
          + (f"; at most 1 / f = {1 / f:.1f}" if f > 0 else ""))
    same = all(r[3].equals(runs[0][3]) for r in runs[1:])
    print(f"the three maps agree row for row (timings apart): {'yes' if same else 'NO'}")
    return 0 if same else 1
