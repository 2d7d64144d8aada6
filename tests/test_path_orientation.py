"""Paths that hold the tool: a fixed orientation or an approach axis, at and between waypoints."""

import dataclasses
import json
import math

import numpy as np
import pytest
from path_cases import HOME, LINE
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hyperik.errors import InputError
from drake_hyperik.paths._baseline import solve_path_baseline
from drake_hyperik.paths._options import PathOptions
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._verify import verify_path
from drake_hyperik.resources import bundled_scenario, urdf_dir
from drake_hyperik.scenario._load import load_scenario, load_scenario_text
from drake_hyperik.scenario._paths import build_path_scene, solve_path_config

ARM7 = f"""
arm: {{model: {urdf_dir() / "arm7_tool.urdf"}, tip_frame: tool0}}
paths:
  - name: held
    kind: line
    points_mm: [[500, -200, 500], [500, 200, 500]]
    waypoints: 12
    home_deg: [-20.34, 19.42, -2.04, -74.9, 0.68, 85.68, 7.68]
    orientation: {{rpy_deg: [180, 0, 150], tolerance_deg: TOL}}
    baseline: false
    whole_path: false
seed: 5
"""


def _segments(q_home, q, per_segment=16):
    """Configurations strictly between consecutive ones (home first), by straight joint-space interpolation."""
    seq = np.vstack([q_home[None], q])
    t = np.arange(1, per_segment) / per_segment
    return np.concatenate([a + t[:, None] * (b - a) for a, b in zip(seq[:-1], seq[1:])])


def _tool_rotation(plant, context, frame, q):
    plant.SetPositions(context, q)
    return frame.CalcPoseInWorld(context).rotation().matrix()


def _angle(c):
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


def test_arm7_line_holds_the_orientation_at_and_between_waypoints():
    """On arm7_tool a held orientation is solved, and tool0 keeps it within tolerance at every waypoint and sample."""
    sc = load_scenario_text(ARM7.replace("TOL", "1.0"))
    ps = build_path_scene(sc)
    path, sols = solve_path_config(ps, sc.paths[0], seed=5)
    rr = sols["redundancy"]
    assert rr.success and set(sols) == {"redundancy"}
    # Recomputed here from the plant's own tool0 frame, not from the library's figures.
    plant = ps.model.plant
    context = plant.CreateDefaultContext()
    tool0 = plant.GetFrameByName("tool0")
    R_WT = RotationMatrix(RollPitchYaw(np.radians([180, 0, 150]))).matrix()
    at = [_angle((np.trace(R_WT.T @ _tool_rotation(plant, context, tool0, x)) - 1) / 2) for x in rr.q]
    between = [
        _angle((np.trace(R_WT.T @ _tool_rotation(plant, context, tool0, x)) - 1) / 2)
        for x in _segments(rr.q_home, rr.q)
    ]
    assert max(at) <= 1.0 and max(between) <= 1.0
    assert np.abs(np.diff(np.vstack([rr.q_home, rr.q]), axis=0)).max() < math.pi  # no wrap in the interpolation
    out = rr.to_json()
    assert out["max_orientation_error_deg"] == pytest.approx(max(at), abs=1e-6)
    assert max(between) <= out["max_orientation_error_deg_between"] + 1e-3 <= 1.0 + 1e-3


def test_an_orientation_lost_only_between_waypoints_fails_verification():
    """Waypoints within the tolerance but a sample between them beyond it make the path not successful."""
    sc = load_scenario_text(ARM7.replace("TOL", "1.0"))
    ps = build_path_scene(sc)
    _, sols = solve_path_config(ps, sc.paths[0], seed=5)
    rr = sols["redundancy"]
    at, between = float(rr.orientation_error_rad.max()), rr.between["max_orientation_error_rad"]
    assert between > at
    rr.held_tool = dataclasses.replace(rr.held_tool, orientation_tolerance_rad=(at + between) / 2)
    rr = verify_path(ps.model, rr, resolution_rad=math.radians(sc.paths[0].sample_resolution_deg))
    assert not rr.success and rr.status == "not_verified"
    assert rr.failed_checks() == [
        f"orientation error {math.degrees(between):.4g} deg between waypoints, above the "
        f"tolerance {math.degrees((at + between) / 2):g} deg"
    ]


def test_paper_arm_line_holds_the_approach_axis(paper_model):
    """On the paper's arm an approach axis is held: its last link within 20 deg of +z at every waypoint and sample."""
    options = PathOptions(approach_axis=(0.0, 0.0, 2.0), approach_angle_rad=math.radians(20))
    rr = verify_path(paper_model, solve_path(paper_model, LINE, q_home=HOME, options=options, seed=3))
    assert rr.success
    plant = paper_model.plant
    context = plant.CreateDefaultContext()
    tip = paper_model.tip  # the paper's tool frame: its last link's x is the tool axis
    axis = np.array([1.0, 0.0, 0.0])
    angles = [_angle((_tool_rotation(plant, context, tip, x) @ axis)[2]) for x in rr.q]
    between = [_angle((_tool_rotation(plant, context, tip, x) @ axis)[2]) for x in _segments(HOME, rr.q)]
    assert max(angles) <= 20.0 and max(between) <= 20.0
    assert rr.to_json()["max_approach_angle_deg"] == pytest.approx(max(angles), abs=1e-6)


@pytest.mark.parametrize(
    "extra, field, words",
    [
        ("baseline: true", "paths[0].orientation", "baseline"),
        ("whole_path: true", "paths[0].orientation", "whole-path"),
    ],
)
def test_a_held_orientation_with_a_method_that_cannot_hold_it_is_refused(extra, field, words):
    """A held orientation with the baseline or the whole-path program is an InputError naming the field."""
    text = ARM7.replace("TOL", "1.0").replace("    baseline: false\n    whole_path: false\n", f"    {extra}\n")
    if "baseline" in extra:
        text = text.replace("    baseline: true\n", "    baseline: true\n    whole_path: false\n")
    else:
        text = text.replace("    whole_path: true\n", "    whole_path: true\n    baseline: false\n")
    with pytest.raises(InputError) as e:
        load_scenario_text(text, file="held.yaml")
    assert f"field '{field}'" in str(e.value) and words in str(e.value)


def test_an_approach_axis_with_the_penalty_formulation_is_refused():
    """An approach axis with obstacles and the penalty method on is refused naming paths[0].approach_axis."""
    text = """
obstacles: [{name: ball, kind: sphere, position_mm: [36, 0, 34], radius_mm: 7}]
paths:
  - {name: p, kind: line, points_mm: [[45, -25, 25], [45, 25, 45]], waypoints: 5,
     approach_axis: [0, 0, 1], approach_angle_deg: 30, baseline: false, whole_path: false}
"""
    with pytest.raises(InputError, match=r"paths\[0\]\.approach_axis.*formulation penalty"):
        load_scenario_text(text, file="p.yaml")
    with pytest.raises(InputError, match="approach_axis.*formulation penalty"):
        PathOptions(formulation="penalty", approach_axis=(0, 0, 1))
    with pytest.raises(InputError, match="orientation_rpy_rad.*baseline"):
        solve_path_baseline(None, LINE, options=PathOptions(orientation_rpy_rad=(0, 0, 0)))


def test_bad_held_tool_values_name_the_field():
    """A bad tolerance or an angle without its axis is an InputError naming the scenario field."""
    with pytest.raises(InputError, match=r"paths\[0\]\.orientation\.tolerance_deg': 0\.0"):
        load_scenario_text(ARM7.replace("TOL", "0"), file="x.yaml")
    with pytest.raises(InputError, match=r"paths\[0\]\.approach_angle_deg"):
        load_scenario_text(
            ARM7.replace("TOL", "1.0").replace(
                "    baseline: false", "    approach_angle_deg: 10\n    baseline: false"
            ),
            file="x.yaml",
        )


def test_a_tolerance_too_tight_to_hold_is_not_solved():
    """A 0.001 deg orientation tolerance, tighter than SQP's answers keep, is reported not solved, naming the orientation."""
    sc = load_scenario_text(ARM7.replace("TOL", "0.001"))
    ps = build_path_scene(sc)
    _, sols = solve_path_config(ps, sc.paths[0], seed=5)
    rr = sols["redundancy"]
    assert not rr.success and rr.status != "solved"
    out = rr.to_json()
    assert out["success"] is False and "orientation error" in out["reason"]


def test_bundled_orientation_scenario_runs_solved(tmp_path):
    """hyperik run on arm7_path_orientation exits 0 and its path is solved, orientation held at and between waypoints."""
    from drake_hyperik.app._cli import main

    src = bundled_scenario("arm7_path_orientation")
    assert load_scenario(src).paths[0].orientation.rpy_deg
    assert main(["run", str(src), "--out", str(tmp_path), "--no-html"]) == 0
    (results,) = tmp_path.glob("**/results.json")
    rr = json.loads(results.read_text())["paths"][0]["methods"]["redundancy"]
    assert rr["success"] and rr["max_orientation_error_deg"] <= 1.0
    assert rr["max_orientation_error_deg_between"] <= 1.0 and rr["min_clearance_mm_between"] > 0
