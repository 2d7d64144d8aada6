"""Base placement: candidates re-express the world in the base frame, scores verified, the best is runnable."""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from drake_hyperik.app._cli import main
from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._checks import APPROACH_SLACK_RAD
from drake_hyperik.reach._grid import scenario_source
from drake_hyperik.reach._place import (
    PlaceSettings,
    candidates,
    placed_scenario_text,
    ranked,
    read_place,
    run_place,
    write_best,
)
from drake_hyperik.reach._place_tasks import load_tasks
from drake_hyperik.scenario._load import load_scenario_text
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier

TASKS = """
approach_angle_deg: 20
tasks:
  - position_mm: [40, 0, 60]
  - position_mm: [30, 0, 30]
  - position_mm: [20, -10, 35]
    approach_axis: [1, 0, 0]
"""
SETTINGS = PlaceSettings((-20, 0, -20, 0, 0, 0), 20, (0.0, 90.0), attempts=1, chunk_candidates=3)


@pytest.fixture(scope="module")
def tasks_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("tasks") / "tasks.yaml"
    path.write_text(TASKS)
    return path


@pytest.fixture(scope="module")
def placed(tasks_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("place")
    src = scenario_source("reach_shelf")
    run_place(src, load_tasks(tasks_file), SETTINGS, out_dir=out, workers=0, progress=False)
    return src, load_tasks(tasks_file), read_place(out)


@pytest.mark.parametrize(
    "text, field",
    [
        ("tasks: []", "tasks"),
        ("tasks: [{position_mm: [1, 2]}]", "tasks[0].position_mm"),
        ("tasks: [{position_mm: [1, 2, 3], axis: [0, 0, 1]}]", "tasks[0].axis"),
        ("tasks: [{position_mm: [1, 2, 3], approach_axis: [0, 0, 0]}]", "tasks[0].approach_axis"),
        ("tasks: [{position_mm: [1, 2, 3]}]\napproach_angle_deg: 0", "approach_angle_deg"),
        ("tasks: [{position_mm: [1, 2, 3]}]\nextra: 1", "extra"),
    ],
)
def test_bad_tasks_files_name_the_file_and_field(tmp_path, text, field):
    """A mistake in the tasks file raises an InputError naming the file and the field."""
    path = tmp_path / "t.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as e:
        load_tasks(path)
    assert e.value.field == field and e.value.file == str(path)


def test_the_placed_scenario_is_the_world_in_the_base_frame(tasks_file):
    """Obstacles and targets of a base at b with yaw psi are R_z(psi)^T (p - b); shapes keep their world pose."""
    src = scenario_source("reach_shelf")
    tasks = load_tasks(tasks_file)
    b, yaw = np.array([10.0, -5.0, 3.0]), 90.0
    sc = load_scenario_text(placed_scenario_text(src, tasks, b, yaw), file="placed")
    world = build_scene(src.load().obstacles)
    placed = build_scene(sc.obstacles)
    c, s = math.cos(math.radians(yaw)), math.sin(math.radians(yaw))
    R_WB = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    for pw, pb in zip(world.parts, placed.parts):
        X_WO, X_BO = pw.X_WG, pb.X_WG
        assert np.allclose(R_WB @ X_BO.translation() + b * 1e-3, X_WO.translation(), atol=1e-12)
        assert np.allclose(R_WB @ X_BO.rotation().matrix(), X_WO.rotation().matrix(), atol=1e-9)
    for p_W, p_B in zip(tasks.points_m, sc.targets_m()):
        assert np.allclose(R_WB @ p_B + b * 1e-3, p_W, atol=1e-12)


def test_candidates_cover_the_region_at_every_yaw():
    """Positions x fastest, then yaw: (nx * ny * nz) x yaws candidates, bounds included."""
    c = candidates(SETTINGS)
    assert len(c) == 2 * 2 * 1 * 2
    assert set(map(tuple, c[:, :3].tolist())) == {(-20, -20, 0), (0, -20, 0), (-20, 0, 0), (0, 0, 0)}
    assert list(c[:, 3]) == [0.0] * 4 + [90.0] * 4


def test_every_reached_task_is_verified_in_the_placed_frame(placed):
    """Each reached task's joints, recomputed here in the candidate's frame: position, approach, clearance."""
    src, tasks, table = placed
    checked = 0
    for row in table.to_pylist():
        text = placed_scenario_text(src, tasks, (row["base_x_mm"], row["base_y_mm"], row["base_z_mm"]), row["yaw_deg"])
        sc = load_scenario_text(text, file="placed")
        arm = sc.load_arm()
        free, verifier = build_model(arm), CollisionVerifier(arm, build_scene(sc.obstacles))
        targets = sc.targets_m()
        psi = math.radians(row["yaw_deg"])
        R_BW = np.array([[math.cos(psi), math.sin(psi), 0], [-math.sin(psi), math.cos(psi), 0], [0, 0, 1.0]])
        assert row["reached"] == len(row["tasks_reached"]) and math.isclose(row["score"], row["reached"] / 3)
        for i, q, clr in zip(row["tasks_reached"], row["q_rad"], row["clearance_mm"]):
            X = free.tip_transform(np.asarray(q))
            assert np.linalg.norm(X.translation() - targets[i]) <= 1e-9 + 1e-12
            if tasks.axes[i] is not None:
                axis_B = X.rotation().matrix() @ arm.tool_axis
                angle = math.acos(np.clip(axis_B @ (R_BW @ np.asarray(tasks.axes[i])), -1, 1))
                assert angle <= tasks.approach_angle_rad + APPROACH_SLACK_RAD
            least = min(d for _, _, d in verifier.distances(np.asarray(q)))
            assert least >= 0.5e-3 - 1e-9 and math.isclose(least * 1e3, clr, abs_tol=1e-6)
            checked += 1
        known = [c for c in row["clearance_mm"] if c is not None]
        assert row["least_clearance_mm"] == (min(known) if known else None)
    assert checked > 0


def test_ranking_and_the_best_placement_runs(placed, tmp_path):
    """Ranked by reached then least clearance; the best written as a scenario that loads with the tasks."""
    src, tasks, table = placed
    rows = ranked(table)
    keys = [(-r["reached"], -(r["least_clearance_mm"] or -math.inf)) for r in rows]
    assert keys == sorted(keys)
    path = write_best(src, tasks, rows[0], tmp_path / "best.yaml")
    sc = load_scenario_text(path.read_text(), file=str(path))
    assert len(sc.targets_mm) == 3 and "hyperik place" in sc.description


def test_cli_place_prints_the_ranking_and_resumes(tasks_file, tmp_path, capsys):
    """``hyperik place`` prints the ranked table, writes the best scenario and the picture; a re-run resumes."""
    out = tmp_path / "p"
    argv = [
        "place",
        "reach_shelf",
        "--tasks",
        str(tasks_file),
        "--base-region-mm",
        "-20",
        "0",
        "0",
        "0",
        "0",
        "0",
        "--step-mm",
        "20",
        "--workers",
        "0",
        "--out",
        str(out),
        "--attempts",
        "0",
    ]
    assert main(argv + ["--max-chunks", "1", "--chunk-candidates", "1"]) == 1
    assert main(argv + ["--chunk-candidates", "1"]) == 0
    text = capsys.readouterr().out
    assert "rank" in text and "best: candidate" in text and "already on disk" in text
    assert (out / "best_placement.yaml").is_file() and (out / "place.png").is_file()
    best = yaml.safe_load((out / "best_placement.yaml").read_text())
    assert len(best["targets_mm"]) == 3


def test_a_model_arm_is_placed_and_its_best_scenario_loads_from_elsewhere(tmp_path):
    """The URDF snake among its ball and post: claims verified in the placed frame; the best loads anywhere."""
    tasks_file = tmp_path / "snake_tasks.yaml"
    tasks_file.write_text(
        "tasks:\n  - position_mm: [90, 20, 10]\n  - position_mm: [60, -40, 30]\n"
        "    approach_axis: [0, 0, -1]\napproach_angle_deg: 30\n"
    )
    src, tasks = scenario_source("snake_clutter"), load_tasks(tasks_file)
    settings = PlaceSettings((0, 10, 0, 0, 0, 0), 10, (0.0,), attempts=1, chunk_candidates=1)
    out = tmp_path / "place"
    run_place(src, tasks, settings, out_dir=out, workers=0, progress=False)
    table = read_place(out)
    checked = 0
    for row in table.to_pylist():
        sc = load_scenario_text(placed_scenario_text(src, tasks, (row["base_x_mm"], 0, 0), 0.0), file="placed")
        arm = sc.load_arm()
        free, verifier = build_model(arm), CollisionVerifier(arm, build_scene(sc.obstacles), self_collision=True)
        for i, q in zip(row["tasks_reached"], row["q_rad"]):
            q = np.asarray(q)
            assert np.linalg.norm(free.tip_position(q) - sc.targets_m()[i]) <= 1e-9 + 1e-12
            assert min(d for _, _, d in verifier.distances(q)) >= 0.5e-3 - 1e-9
            assert all(d >= 0 for _, _, d in verifier.self_distances(q))
            checked += 1
    assert checked > 0
    best = write_best(src, tasks, ranked(table)[0], tmp_path / "elsewhere" / "best.yaml")
    assert load_scenario_text(best.read_text(), file=str(best), base_dir=best.parent).load_arm().dof == 13


def test_the_example_tasks_file_loads():
    """tasks/reach_shelf.yaml is a valid tasks file: three tasks, one with an approach axis."""
    tasks = load_tasks(Path(__file__).resolve().parent.parent / "tasks" / "reach_shelf.yaml")
    assert len(tasks.points_m) == 3 and sum(a is not None for a in tasks.axes) == 1
