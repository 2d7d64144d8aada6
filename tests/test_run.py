"""Running scenarios (app.run, app.model_run, app.paths): results on disk, one failure never loses the others."""

import json
from pathlib import Path

import pytest

from drake_hyperik.app._paths import run_paths
from drake_hyperik.scenario._load import load_scenario_text

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _main(*args):
    from drake_hyperik.app._cli import main

    return main([str(a) for a in args])


def test_run_paths_writes_results_of_a_partly_solved_path(tmp_path):
    """run_paths returns JSON-ready results and writes CSV, PNG and HTML even when a waypoint fails."""
    sc = load_scenario_text(
        "paths:\n"
        "  - {name: out, kind: line, points_mm: [[40, 0, 40], [40, 0, 130]], waypoints: 10,"
        " home_deg: [0, 20, 0, 20, 0, 20, 0, 20, 0], whole_path: false}\n"
        "seed: 4\n",
        file="partial.yaml",
    )
    res = run_paths(sc, tmp_path, log=lambda msg: None)
    entry = json.loads(json.dumps(res))["paths"][0]
    rr = entry["methods"]["redundancy"]
    assert rr["failed_waypoint"] == 5 and rr["solved_waypoints"] == 5
    assert entry["seed"] == 4 and len(entry["waypoints_mm"]) == 10
    rows = (tmp_path / entry["files"]["redundancy_csv"]).read_text().strip().splitlines()
    assert len(rows) == 1 + 5
    assert rows[0].startswith("waypoint,x_mm,y_mm,z_mm,q1_deg")
    for key in ("joints_png", "configurations_png", "motion_html"):
        assert (tmp_path / entry["files"][key]).stat().st_size > 0


def test_a_target_that_raises_never_loses_the_others(tmp_path, capsys, monkeypatch):
    """An unexpected error in one target is recorded as that target's error; the others are solved (exit 1)."""
    import drake_hyperik.app._run as run

    real = run.solve_ik

    def flaky(model, p, **kw):
        if kw["seed"] == 1:
            raise RuntimeError("solver crashed")
        return real(model, p, **kw)

    monkeypatch.setattr(run, "solve_ik", flaky)
    sc = tmp_path / "three.yaml"
    sc.write_text("targets_mm: [[18, 18, 20], [20, 10, 30], [10, 20, 30]]\nsolver: {history: false}\n")
    assert _main("run", sc, "--out", tmp_path / "out", "--no-html") == 1
    res = json.loads((tmp_path / "out" / "three" / "results.json").read_text())["targets"]
    assert [t["success"] for t in res] == [True, False, True]
    assert res[1]["status"] == "error" and "RuntimeError: solver crashed" in res[1]["reason"]


def test_ctrl_c_keeps_what_was_solved(tmp_path, capsys, monkeypatch):
    """Ctrl-C during a run exits 130 and leaves the targets solved so far in results.json, marked interrupted."""
    import drake_hyperik.app._run as run

    real = run.solve_ik

    def interrupted(model, p, **kw):
        if kw["seed"] == 1:
            raise KeyboardInterrupt
        return real(model, p, **kw)

    monkeypatch.setattr(run, "solve_ik", interrupted)
    sc = tmp_path / "two.yaml"
    sc.write_text("targets_mm: [[18, 18, 20], [20, 10, 30]]\nsolver: {history: false}\n")
    assert _main("run", sc, "--out", tmp_path / "out", "--no-html") == 130
    res = json.loads((tmp_path / "out" / "two" / "results.json").read_text())
    assert res["interrupted"] and [t["success"] for t in res["targets"]] == [True]


def test_a_path_that_raises_never_loses_the_others(tmp_path, capsys, monkeypatch):
    """An unexpected error in one path is recorded as that path's error; the other path is solved and written."""
    import drake_hyperik.app._paths as paths

    real = paths.solve_path_config

    def flaky(ps, cfg, **kw):
        if cfg.name == "broken":
            raise RuntimeError("path solver crashed")
        return real(ps, cfg, **kw)

    monkeypatch.setattr(paths, "solve_path_config", flaky)
    line = "kind: line, points_mm: [[18, 18, 20], [20, 18, 20]], waypoints: 3, baseline: false, whole_path: false"
    sc = tmp_path / "paths.yaml"
    sc.write_text(f"paths: [{{name: broken, {line}}}, {{name: fine, {line}}}]\n")
    assert _main("run", sc, "--out", tmp_path / "out", "--no-html") == 1
    entries = json.loads((tmp_path / "out" / "paths" / "results.json").read_text())["paths"]
    assert "RuntimeError: path solver crashed" in entries[0]["error"]
    assert entries[1]["methods"]["redundancy"]["success"]
    assert (tmp_path / "out" / "paths" / entries[1]["files"]["joints_png"]).exists()


@pytest.mark.parametrize("name", ["snake_pose", "arm7_pose"])
def test_bundled_pose_scenarios_run_verified(tmp_path, name):
    """hyperik run solves every target and pose of the bundled model-file scenarios, verified in both errors."""
    from drake_hyperik.app._run import run_scenario
    from drake_hyperik.scenario._load import load_scenario

    res = run_scenario(load_scenario(SCENARIOS / f"{name}.yaml"), name=name, out_dir=tmp_path, html=False, quick=True)
    poses = [t for t in res["targets"] if "rpy_deg" in t]
    assert len(poses) == 4 and all(t["success"] for t in res["targets"])
    assert all(t["orientation_error_deg"] <= t["orientation_tolerance_deg"] for t in poses)
    assert all(t["error_mm"] <= 1e-6 for t in res["targets"])
    assert (tmp_path / "results.json").is_file() and (tmp_path / "configurations.png").is_file()


def test_bundled_clutter_scenario_runs_verified(tmp_path):
    """hyperik run on snake_clutter verifies every answer by exact distances and reports the target in the ball."""
    from drake_hyperik.app._run import run_scenario
    from drake_hyperik.scenario._load import load_scenario

    res = run_scenario(
        load_scenario(SCENARIOS / "snake_clutter.yaml"),
        name="snake_clutter",
        out_dir=tmp_path,
        html=False,
        quick=True,
        plots=False,
    )
    status = [t["status"] for t in res["targets"]]
    assert status == ["solved", "solved", "infeasible", "solved"]
    assert all(t["min_distance_mm"] >= 0 and t["clearance_constraint_holds"] for t in res["targets"] if t["success"])
    assert res["clutter"]["geometry"] == "exact"


def test_declared_outcomes_decide_the_exit_code_and_the_last_lines_say_why(tmp_path, capsys):
    """A target ending as its scenario declares counts "as declared" (exit 0); a declared one that is solved,
    or an undeclared one not solved, is named in the run's last lines (exit 1); a refused file has a row."""
    from drake_hyperik.app._run import run_scenarios

    far = "targets_mm: [[18, 18, 20], [500, 0, 0]]\nsolver: {name: lm, history: false}\n"
    (tmp_path / "declared.yaml").write_text(far + "expect: [{target: 1, outcome: unreachable}]\n")
    assert run_scenarios([tmp_path / "declared.yaml"], out_dir=tmp_path / "a", html=False) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("declared "))
    assert row.split()[1:4] == ["2", "1", "1"]  # targets, solved, as declared

    (tmp_path / "wrong.yaml").write_text(far + "expect: [{target: 0, outcome: infeasible, why: on purpose}]\n")
    (tmp_path / "refused.yaml").write_text("targets_mm: [[18, 18]]\n")
    code = run_scenarios([tmp_path / "wrong.yaml", tmp_path / "refused.yaml"], out_dir=tmp_path / "b", html=False)
    assert code == 2
    out = capsys.readouterr().out.splitlines()
    assert any(line.startswith("refused ") and "targets_mm[0]" in line for line in out)
    assert out[-2].startswith("  wrong: target 0 [18.0, 18.0, 20.0] mm: solved (declared infeasible: on purpose")
    assert out[-1].startswith("  wrong: target 1 [500.0, 0.0, 0.0] mm: unreachable (")


def _without_times(value):
    """A results.json tree with every wall-time field removed (the only thing allowed to differ)."""
    if isinstance(value, dict):
        return {
            k: _without_times(v)
            for k, v in value.items()
            if not (k.endswith("_s") or k in ("elapsed_s", "solve_time_s", "verify_time_s", "stopped_by"))
        }
    if isinstance(value, list):
        return [_without_times(v) for v in value]
    return value


def test_two_runs_at_the_same_seed_write_identical_results_even_under_load(tmp_path):
    """`hyperik run` twice (the second beside a CPU-burning process) writes the same results.json apart from times."""
    import json
    import multiprocessing
    import time as _time

    from drake_hyperik.app._cli import main
    from drake_hyperik.resources import bundled_scenario

    files = [str(bundled_scenario(n)) for n in ("fig13_mixed", "table4_snopt", "fig19_semicircle_sphere")]
    assert main(["run", "--quick", "--no-html", "--no-plots", "--out", str(tmp_path / "a"), *files]) == 0
    burner = multiprocessing.get_context("spawn").Process(target=_burn, args=(_time.time() + 60,), daemon=True)
    burner.start()
    try:
        assert main(["run", "--quick", "--no-html", "--no-plots", "--out", str(tmp_path / "b"), *files]) == 0
    finally:
        burner.terminate()
    for name in ("fig13_mixed", "table4_snopt", "fig19_semicircle_sphere"):
        a = json.loads((tmp_path / "a" / name / "results.json").read_text())
        b = json.loads((tmp_path / "b" / name / "results.json").read_text())
        assert _without_times(a) == _without_times(b), name


def _burn(until: float) -> None:
    import time as _time

    x = 0
    while _time.time() < until:
        x += 1


def _count_builds(monkeypatch) -> list[int]:
    """Record the obstacle count of every arm plant built from now on (the arm cache emptied first)."""
    import drake_hyperik.arm._plant as plant

    builds: list[int] = []
    real = plant.ArmModel.__init__

    def counting(self, source, obstacles=()):
        builds.append(len(tuple(obstacles)))
        real(self, source, obstacles)

    monkeypatch.setattr(plant.ArmModel, "__init__", counting)
    monkeypatch.setattr(plant, "_ARMS", {})
    return builds


def test_a_position_scenario_builds_one_plant(tmp_path, monkeypatch):
    """A position scenario without obstacles builds exactly one plant, the arm read from it (the minimum)."""
    from drake_hyperik.app._run import run_scenario

    builds = _count_builds(monkeypatch)
    sc = load_scenario_text(
        "arm: {modules: 3}\ntargets_mm: [[18, 18, 20], [20, 10, 30]]\nsolver: {history: false}\n", file="one.yaml"
    )
    res = run_scenario(sc, name="one", out_dir=tmp_path, html=False, quick=True, plots=False)
    assert all(t["success"] for t in res["targets"])
    assert builds == [0]


def test_a_path_scenario_among_obstacles_builds_each_plant_once(tmp_path, monkeypatch):
    """A path scenario among obstacles builds three plants: the arm's own (read once per process) and the two
    it uses, the constraint's and the exact verifier's (the paths reuse the clutter solver's; six before)."""
    from drake_hyperik.app._run import run_scenario

    builds = _count_builds(monkeypatch)
    sc = load_scenario_text(
        "arm: {modules: 3}\n"
        "obstacles: [{name: ball, kind: sphere, position_mm: [30, 0, 60], radius_mm: 5}]\n"
        "paths:\n"
        "  - {name: under, kind: line, points_mm: [[30, -10, 45], [30, 10, 45]], waypoints: 5,"
        " baseline: false, whole_path: false, penalty_method: false}\n"
        "seed: 3\n",
        file="ball.yaml",
    )
    res = run_scenario(sc, name="ball", out_dir=tmp_path, html=True, quick=True)
    assert res["paths"][0]["methods"]["redundancy"]["solved_waypoints"] == 5
    assert sorted(builds) == [0, 1, 1]


def test_a_refused_scenario_among_several_has_its_row_and_reason(tmp_path, capsys, monkeypatch):
    """A scenario refused as not supported (at load or while it runs) gets a "refused" row with its field and reason in
    the summary and on the run's page; the others run and keep their rows."""
    import drake_hyperik.app._run as run
    from drake_hyperik.errors import Unsupported

    ok = "targets_mm: [[18, 18, 20]]\nsolver: {name: lm, history: false}\n"
    (tmp_path / "a_ok.yaml").write_text(ok)
    (tmp_path / "b_refused_at_load.yaml").write_text(
        "targets_mm: [[18, 18, 20]]\nposes: [{position_mm: [18, 18, 20]}]\nsolver: {approach_axis: [0, 0, 1]}\n"
    )
    (tmp_path / "c_refused_running.yaml").write_text(ok + "seed: 77\n")
    real = run.build_setup

    def refusing(sc):
        if sc.seed == 77:
            raise Unsupported("solver.name", "lm", "cannot do this scenario (a refusal while it runs)")
        return real(sc)

    monkeypatch.setattr(run, "build_setup", refusing)
    code = run.run_scenarios(sorted(tmp_path.glob("*.yaml")), out_dir=tmp_path / "out", html=False)
    assert code == run.EXIT_BAD_INPUT
    rows = {line.split()[0]: line for line in capsys.readouterr().out.splitlines() if line[:2] in ("a_", "b_", "c_")}
    assert rows["a_ok"].split()[1:3] == ["1", "1"]  # targets, solved
    assert "refused:" in rows["b_refused_at_load"] and "solver.approach_axis" in rows["b_refused_at_load"]
    assert "not supported" in rows["b_refused_at_load"]
    assert "refused:" in rows["c_refused_running"] and "a refusal while it runs" in rows["c_refused_running"]
    page = (tmp_path / "out" / "index.html").read_text()
    assert "solver.approach_axis" in page and "a refusal while it runs" in page
