"""Reachability maps and sweeps on Dask: deterministic, resumable, fault tolerant, verified."""

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._acceptance import Task, accept
from drake_hyperik.reach._engine import Chunk, run_chunks
from drake_hyperik.reach._files import read_chunks
from drake_hyperik.reach._grid import (
    ReachSettings,
    build_grid,
    chunk_seeds,
    default_region_mm,
    point_seeds,
    scenario_source,
)
from drake_hyperik.reach._map import map_reach, plan_map, read_map
from drake_hyperik.reach._point import solve_chunk
from drake_hyperik.reach._rows import MAP_SCHEMA
from drake_hyperik.reach._sweep import load_sweep_spec, read_sweep, run_sweep
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier

# 27 points beside the shelf of scenarios/reach_shelf.yaml: solved, blocked, infeasible and unreachable ones.
SETTINGS = ReachSettings(region_mm=(40, 60, -30, -10, 45, 65), step_mm=10, starts=2, attempts=4, chunk_points=9)
TESTS = Path(__file__).resolve().parent


def _rows(table):
    return table.drop_columns(["time_s"])


@pytest.fixture(scope="module")
def shelf():
    return scenario_source("reach_shelf")


@pytest.fixture(scope="module")
def serial_map(shelf, tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    map_reach(shelf, SETTINGS, out_dir=out, workers=0, progress=False)
    return read_map(out)


@pytest.fixture(scope="module")
def cluster():
    """An existing 2-worker cluster whose workers can import this test module."""
    from distributed import LocalCluster

    old = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join([str(TESTS)] + ([old] if old else []))
    try:
        c = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0")
    finally:
        if old is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = old
    yield c
    c.close()


def solve_chunk_dying_once(payload):
    """``solve_chunk``, but the first attempt at a chunk kills its worker process (while the marker is absent)."""
    marker, task = payload
    if not Path(marker).exists():
        Path(marker).write_text("killed once")
        os._exit(1)
    return solve_chunk(task)


def solve_chunk_failing_once(payload):
    """``solve_chunk``, but the first attempt at every chunk raises (while its marker is absent)."""
    marker, task = payload
    mark = Path(f"{marker}-{task.start}")
    if not mark.exists():
        mark.write_text("failed once")
        raise RuntimeError("a transient failure")
    return solve_chunk(task)


def test_default_region_is_the_reach_box_above_the_base():
    """The default region of the paper's arm is shoulder +- 80 mm on x and y and 0..100 mm on z, on the step."""
    from drake_hyperik.arm._kinematics import PAPER_ARM

    assert default_region_mm(PAPER_ARM, 10.0) == (-80.0, 80.0, -80.0, 80.0, 0.0, 100.0)
    assert default_region_mm(PAPER_ARM, 30.0) == (-90.0, 90.0, -90.0, 90.0, 0.0, 120.0)
    g = build_grid((0, 20, 0, 0, -5, 5), 10.0)
    assert g.shape == (3, 1, 2) and g.points_mm()[4].tolist() == [10.0, 0.0, 5.0]
    assert point_seeds(3, 7) == point_seeds(3, 7) != point_seeds(3, 8)


@pytest.mark.parametrize(
    "seed, start, stop", [(0, 0, 64), (13, 64, 130), (2**32 - 1, 2**32 - 40, 2**32), (2**32 + 5, 3, 9), (7, 5, 5)]
)
def test_a_chunks_seeds_are_its_points_seeds(seed, start, stop):
    """The seeds of a chunk computed at once are each point's ``SeedSequence([seed, index])`` ones, wide seeds too."""
    assert chunk_seeds(seed, start, stop) == [point_seeds(seed, i) for i in range(start, stop)]


@pytest.mark.parametrize(
    "kwargs, flag",
    [
        ({"step_mm": 0}, "--step-mm"),
        ({"starts": -1}, "--starts"),
        ({"region_mm": (0, 1, 5, 2, 0, 1)}, "--region-mm"),
        ({"seed": -3}, "--seed"),
        ({"attempts": 0}, "--attempts"),
    ],
)
def test_bad_settings_are_refused_naming_the_flag(kwargs, flag):
    """Each bad map setting raises an InputError that names its command-line flag."""
    with pytest.raises(InputError) as e:
        ReachSettings(**kwargs)
    assert e.value.field == flag


def test_every_reported_success_is_verified_by_fk_and_exact_distances(shelf, serial_map):
    """Every collision-free row's joints reach the point by Drake FK and keep the scenario's clearance (exact distances)."""
    sc = shelf.load()
    arm = sc.arm_spec()
    model, verifier = build_model(arm), CollisionVerifier(arm, build_scene(sc.obstacles))
    clearance_m = sc.collision.clearance_mm / 1000
    rows = serial_map.to_pylist()
    statuses = {r["status"] for r in rows}
    assert {"solved", "blocked", "infeasible", "unreachable"} <= statuses, statuses
    for r in rows:
        assert r["collision_free"] == (r["status"] == "solved")
        if not r["collision_free"]:
            assert r["q_rad"] is None and r["stage"] is None and (r["status"] != "blocked" or r["reachable"])
            continue
        p = np.array([r["x_mm"], r["y_mm"], r["z_mm"]]) / 1000
        assert model.position_error_m(r["q_rad"], p) <= 1e-9
        report = verifier.check(r["q_rad"])
        assert report.collision_free and report.min_distance_m * 1000 == pytest.approx(r["clearance_mm"])
        ok, _ = accept(model, r["q_rad"], Task(p, tolerance_m=1e-9, clearance_m=clearance_m), verifier)
        assert ok and r["reachable"] and 1 <= r["n_solutions"] <= 1 + SETTINGS.starts
        assert r["stage"] in ("lm", "lm_directions", "clutter")


def test_rows_do_not_depend_on_the_chunking(shelf, serial_map, tmp_path):
    """The same map cut into chunks of 4 points (so other neighbours share a kernel call) equals the 9-point one."""
    map_reach(shelf, dataclasses.replace(SETTINGS, chunk_points=4), out_dir=tmp_path, workers=0, progress=False)
    assert _rows(read_map(tmp_path)).equals(_rows(serial_map))


_PREPARED: list = []


def _prepare_recording(payload):
    _PREPARED.append(payload)


def _prepare_raising(payload):
    raise RuntimeError("no models today")


def _solve_rows(payload):
    return [{"point": payload, "prepared": len(_PREPARED)}]


def test_prepare_runs_once_before_the_clock_and_a_failing_one_is_passed_over(tmp_path):
    """A job's prepare runs once, on the first chunk's payload, before any chunk; one that raises fails nothing."""
    import pyarrow as pa

    schema = pa.schema([("point", pa.int64()), ("prepared", pa.int64())])
    chunks = [Chunk(k, 1, k) for k in range(3)]
    _PREPARED.clear()
    s = run_chunks(
        chunks,
        _solve_rows,
        out_dir=tmp_path / "a",
        manifest={"job": 1},
        schema=schema,
        prepare=_prepare_recording,
        workers=0,
        progress=False,
    )
    assert _PREPARED == [0] and s.complete and s.prepare_s >= 0
    assert read_chunks(tmp_path / "a", schema).column("prepared").to_pylist() == [1, 1, 1]
    s = run_chunks(
        chunks,
        _solve_rows,
        out_dir=tmp_path / "b",
        manifest={"job": 1},
        schema=schema,
        prepare=_prepare_raising,
        workers=0,
        progress=False,
    )
    assert s.complete and s.rows_computed == 3


def test_two_worker_local_cluster_gives_exactly_the_serial_map(shelf, serial_map, tmp_path):
    """A map computed on a 2-worker LocalCluster equals the serial one row for row (timings apart)."""
    _, s = map_reach(shelf, SETTINGS, out_dir=tmp_path, workers=2, progress=False)
    assert s.where == "local cluster of 2 worker(s)" and s.computed == 3
    assert _rows(read_map(tmp_path)).equals(_rows(serial_map))


def test_a_killed_workers_chunk_is_recomputed(shelf, serial_map, cluster, tmp_path):
    """A chunk whose worker process dies mid-chunk is redone on an existing cluster; the map equals the serial one."""
    job = plan_map(shelf, SETTINGS)
    marker = tmp_path / "killed"
    chunks = [dataclasses.replace(c, payload=(str(marker), c.payload)) for c in job.chunks]
    s = run_chunks(
        chunks,
        solve_chunk_dying_once,
        out_dir=tmp_path / "map",
        manifest=job.manifest(),
        schema=MAP_SCHEMA,
        scheduler=cluster.scheduler_address,
        progress=False,
    )
    assert marker.exists() and s.complete and s.where == cluster.scheduler_address
    assert _rows(read_map(tmp_path / "map")).equals(_rows(serial_map))


def test_a_chunk_that_raises_is_retried(shelf, serial_map, cluster, tmp_path):
    """A chunk whose first attempt raises is retried (retries=2) and the map equals the serial one."""
    job = plan_map(shelf, SETTINGS)
    chunks = [dataclasses.replace(c, payload=(str(tmp_path / "failed"), c.payload)) for c in job.chunks]
    s = run_chunks(
        chunks,
        solve_chunk_failing_once,
        out_dir=tmp_path / "map",
        manifest=job.manifest(),
        schema=MAP_SCHEMA,
        scheduler=cluster.scheduler_address,
        progress=False,
    )
    assert s.complete and len(list(tmp_path.glob("failed-*"))) == 3
    assert _rows(read_map(tmp_path / "map")).equals(_rows(serial_map))


def test_the_scheduler_address_from_the_environment_is_used_unchanged(shelf, cluster, tmp_path, monkeypatch):
    """With DASK_SCHEDULER_ADDRESS set, a map runs on that cluster, and an explicit worker count is refused."""
    from drake_hyperik.reach._engine import SCHEDULER_ENV

    monkeypatch.setenv(SCHEDULER_ENV, cluster.scheduler_address)
    _, s = map_reach(shelf, SETTINGS, out_dir=tmp_path, max_chunks=1, progress=False)
    assert s.where == cluster.scheduler_address and s.computed == 1
    assert len(cluster.workers) == 2
    with pytest.raises(InputError, match="DASK_SCHEDULER_ADDRESS"):
        map_reach(shelf, SETTINGS, out_dir=tmp_path, workers=2, progress=False)


def test_a_rerun_resumes_and_other_arguments_are_refused(shelf, serial_map, tmp_path):
    """A map stopped after one chunk resumes to the full map; other arguments into its folder are an InputError."""
    _, first = map_reach(shelf, SETTINGS, out_dir=tmp_path, workers=0, max_chunks=1, progress=False)
    _, second = map_reach(shelf, SETTINGS, out_dir=tmp_path, workers=0, progress=False)
    assert (first.computed, first.complete, second.skipped, second.computed) == (1, False, 1, 2)
    assert _rows(read_map(tmp_path)).equals(_rows(serial_map))
    with pytest.raises(InputError, match="starts: 2 there, 3 now"):
        map_reach(shelf, dataclasses.replace(SETTINGS, starts=3), out_dir=tmp_path, workers=0, progress=False)


def _spec(tmp_path, text):
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    return path


def test_a_sweep_stopped_part_way_then_rerun_equals_a_full_run(tmp_path):
    """A sweep interrupted after two chunks and run again gives the same rows as one uninterrupted run."""
    spec = _spec(
        tmp_path,
        "scenarios: [fig12_three_spheres, reach_shelf]\nseeds: [0, 1]\nmethods: [constraint/snopt]\n"
        "max_attempts: 20\ntime_budget_s: 100\n",
    )
    _, part = run_sweep(spec, out_dir=tmp_path / "a", workers=0, max_chunks=2, progress=False)
    _, rest = run_sweep(spec, out_dir=tmp_path / "a", workers=0, progress=False)
    _, full = run_sweep(spec, out_dir=tmp_path / "b", workers=0, progress=False)
    assert (part.computed, rest.skipped, rest.computed, full.computed) == (2, 2, 2, 4)
    a, b = read_sweep(tmp_path / "a"), read_sweep(tmp_path / "b")
    assert a.num_rows == 1 * 2 + 2 * 2 and _rows(a).equals(_rows(b))
    assert all(a.column("success").to_pylist())
    from drake_hyperik.app._cli import main

    assert main(["sweep", str(spec), "--workers", "0", "--out", str(tmp_path / "b")]) == 0  # all on disk: the table


@pytest.mark.parametrize(
    "text, field",
    [
        ("scenarios: [fig12_three_spheres]\nseeds: [0]\nmethod: [constraint/snopt]\n", "method"),
        ("scenarios: [fig12_three_spheres]\nseeds: [0]\nmethods: [constraint/nlopt]\n", "methods[0]"),
        ("scenarios: [no_such_scene]\nseeds: [0]\n", "scenarios[0]"),
        ("scenarios: [fig12_three_spheres]\nseeds: [0, -1]\n", "seeds[1]"),
        ("scenarios: [fig12_three_spheres]\n", "seeds"),
    ],
)
def test_bad_sweep_specs_name_the_file_and_field(tmp_path, text, field):
    """A mistake in a sweep spec raises an InputError naming the spec file and the field."""
    spec = _spec(tmp_path, text)
    with pytest.raises(InputError) as e:
        load_sweep_spec(spec)
    assert e.value.field == field and e.value.file == str(spec)


def test_cli_reach_writes_chunks_pictures_and_resumes(tmp_path, capsys):
    """``hyperik reach`` writes Parquet chunks, a manifest, slice PNGs and the HTML view; a re-run skips every chunk."""
    from drake_hyperik.app._cli import main

    argv = [
        "reach",
        "reach_shelf",
        "--region-mm",
        "20",
        "40",
        "-10",
        "10",
        "45",
        "65",
        "--starts",
        "0",
        "--attempts",
        "3",
        "--chunk-points",
        "9",
        "--workers",
        "0",
        "--out",
        str(tmp_path),
    ]
    assert main(argv) == 0
    assert len(list((tmp_path / "chunks").glob("chunk-*.parquet"))) == 3
    for name in ("manifest.json", "slices_z.png", "slices_y.png", "map.html"):
        assert (tmp_path / name).stat().st_size > 0, name
    assert main(argv + ["--no-html"]) == 0
    assert "0 chunk(s) computed (serial), 3 already on disk" in capsys.readouterr().out
    assert main(argv[:-4] + ["--workers", "1", "--scheduler", "tcp://127.0.0.1:1", "--out", str(tmp_path)]) == 2


def test_a_point_off_a_face_is_reached_along_an_approach_direction(tmp_path):
    """Where every position-only LM answer hits the block (1 mm off its face), pose LM along a direction clears it."""
    fig13 = scenario_source("fig13_mixed")
    settings = ReachSettings(region_mm=(20, 20, 30, 30, 20, 20), step_mm=10, starts=0, seed=0)
    map_reach(fig13, settings, out_dir=tmp_path, workers=0, progress=False)
    (row,) = read_map(tmp_path).to_pylist()
    assert (row["status"], row["stage"], row["n_solutions"]) == ("solved", "lm_directions", None)
    sc = fig13.load()
    model, verifier = build_model(sc.arm_spec()), CollisionVerifier(sc.arm_spec(), build_scene(sc.obstacles))
    task = Task(np.array([0.02, 0.03, 0.02]), tolerance_m=1e-9, clearance_m=sc.collision.clearance_mm / 1000)
    assert accept(model, row["q_rad"], task, verifier)[0]


def test_a_point_outside_the_workspace_ends_not_solved_once_its_obstacle_free_restarts_stall(tmp_path):
    """A point inside the snake's reach ball that its joint limits keep it from (no LM answer reaches it) is not_solved after STALL_ATTEMPTS obstacle-free SNOPT restarts in a row without a lower error, fewer than --attempts, its reason saying so."""
    import re

    from drake_hyperik.reach._point import STALL_ATTEMPTS

    snake = scenario_source("snake_clutter")
    settings = ReachSettings(region_mm=(-80, -80, -120, -120, 0, 0), step_mm=10, starts=2, seed=0, attempts=10)
    map_reach(snake, settings, out_dir=tmp_path, workers=0, progress=False)
    (row,) = read_map(tmp_path).to_pylist()
    assert (row["status"], row["reachable"], row["collision_free"]) == ("not_solved", False, False)
    m = re.search(
        r"nor in (\d+) obstacle-free SNOPT attempt\(s\) \(the last (\d+) in a row made no progress\)", row["reason"]
    )
    assert m is not None, row["reason"]
    free, stalled = int(m.group(1)), int(m.group(2))
    assert stalled == STALL_ATTEMPTS and STALL_ATTEMPTS < free < settings.attempts


def test_a_point_at_full_reach_stays_blocked_once_its_restarts_stall(tmp_path):
    """At full reach, where the straight arm crosses the post, the fallback stops after STALL_ATTEMPTS restarts in a row without progress, and the point stays blocked (reachable), its reason naming the attempts made and those the iteration cap stopped."""
    import re

    from drake_hyperik.reach._point import STALL_ATTEMPTS

    fig13 = scenario_source("fig13_mixed")
    settings = ReachSettings(region_mm=(80, 80, 0, 0, 20, 20), step_mm=10, starts=2, seed=0, attempts=10)
    map_reach(fig13, settings, out_dir=tmp_path, workers=0, progress=False)
    (row,) = read_map(tmp_path).to_pylist()
    assert (row["status"], row["reachable"], row["collision_free"]) == ("blocked", True, False)
    m = re.search(
        r"and (\d+) attempt\(s\) of the constraint formulation \((\d+) stopped at snopt's 300-iteration cap; "
        r"the last (\d+) in a row made no progress\)",
        row["reason"],
    )
    assert m is not None, row["reason"]
    attempts, capped, stalled = int(m.group(1)), int(m.group(2)), int(m.group(3))
    assert stalled == STALL_ATTEMPTS and STALL_ATTEMPTS < attempts < settings.attempts and capped <= attempts


def test_the_lm_stages_order_changes_which_answers_are_tried_first_not_what_a_point_gets(monkeypatch):
    """Answers near the bounding boxes wait (no screen for the clear ones): the statuses and solution counts of
    a fig13 sub-map equal those with every answer taken in solve order, with fewer HasCollisions screens."""
    from drake_hyperik.reach._grid import chunk_seeds
    from drake_hyperik.reach._point import PointSolver

    fig13 = scenario_source("fig13_mixed")
    settings = ReachSettings(region_mm=(-30, 30, -30, 30, 10, 50), step_mm=20, starts=2, seed=0, attempts=4)
    job = plan_map(fig13, settings)
    grid = job.grid
    points = grid.points_mm(0, grid.size)
    seeds = list(chunk_seeds(0, 0, grid.size))
    screens = {"guess": 0, "in order": 0}
    out = {}
    for label in screens:
        solver = PointSolver(fig13, attempts=4, starts=2)
        if label == "in order":
            solver._near = None
        real = solver.verifier.model.query_object

        def counted(q, _real=real, _label=label):
            screens[_label] += 1
            return _real(q)

        monkeypatch.setattr(solver.verifier.model, "query_object", counted)
        out[label] = solver.solve_points(range(grid.size), points, seeds)
    assert len(out["guess"]) == grid.size
    for a, b in zip(out["guess"], out["in order"]):
        assert (a["status"], a["n_solutions"]) == (b["status"], b["n_solutions"])
    assert any(r["status"] == "solved" for r in out["guess"])
    assert screens["guess"] < screens["in order"]


def test_the_warm_up_leaves_a_chunks_rows_unchanged(shelf):
    """A solver warmed up first (the kernels, the box count, the screen and the acceptance run once) gives
    the same rows, timings apart, as one that was not, on the 27 points beside the shelf."""
    from drake_hyperik.reach._grid import chunk_seeds
    from drake_hyperik.reach._point import PointSolver

    grid = plan_map(shelf, dataclasses.replace(SETTINGS, seed=0)).grid
    points, seeds = grid.points_mm(0, grid.size), list(chunk_seeds(0, 0, grid.size))
    rows = []
    for warm in (False, True):
        solver = PointSolver(shelf, attempts=SETTINGS.attempts, starts=SETTINGS.starts)
        if warm:
            solver.warm_up()
        solved = solver.solve_points(range(grid.size), points, seeds)
        rows.append([{k: v for k, v in r.items() if k != "time_s"} for r in solved])
    assert rows[0] == rows[1] and any(r["status"] == "solved" for r in rows[0])
