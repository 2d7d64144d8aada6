"""Capability maps (reachability along approach directions): deterministic, resumable, every claim verified."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from drake_hyperik.app._cli import main
from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._checks import APPROACH_SLACK_RAD
from drake_hyperik.reach._capability import pair_seeds
from drake_hyperik.reach._capmap import CapabilitySettings, map_capability, plan_capability, read_capability
from drake_hyperik.reach._directions import DirectionSettings, fibonacci_directions, read_directions, tool_frames
from drake_hyperik.reach._grid import ReachSettings, ScenarioSource, scenario_source
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier

ROOT = Path(__file__).resolve().parent.parent
# 12 points of fig13_mixed's clutter x 8 directions; the SNOPT fallback on (one attempt per pair).
SETTINGS = ReachSettings(region_mm=(0, 20, 10, 30, 20, 30), step_mm=10, chunk_points=4)
CAPABILITY = CapabilitySettings(DirectionSettings(8, 15.0), snopt_attempts=1)
ARM7 = f"""
arm:
  model: {ROOT / "urdf" / "arm7_tool.urdf"}
  tip_frame: tool0
obstacles:
  - {{name: ball, kind: sphere, position_mm: [500, 0, 500], radius_mm: 80}}
collision:
  geometry: exact
targets_mm:
  - [400, 300, 600]
seed: 7
"""


def _rows(table):
    return table.drop_columns(["time_s"])


@pytest.fixture(scope="module")
def fig13():
    return scenario_source("fig13_mixed")


@pytest.fixture(scope="module")
def serial(fig13, tmp_path_factory):
    out = tmp_path_factory.mktemp("capability")
    map_capability(fig13, SETTINGS, CAPABILITY, out_dir=out, workers=0, progress=False)
    return out, read_capability(out)


def _verify_claims(source: ScenarioSource, out: Path, table) -> int:
    """Recompute every claimed pair here: Drake FK on a fresh model, the approach angle, exact distances."""
    sc = source.load()
    arm = sc.load_arm()
    free = build_model(arm)
    scene = build_scene(sc.obstacles)
    verifier = CollisionVerifier(
        arm,
        scene,
        self_collision=bool(
            sc.collision.self_collision if sc.collision.self_collision is not None else arm.spec is None
        ),
    )
    clearance_m = sc.collision.clearance_mm * 1e-3
    directions = read_directions(out)
    settings = json.loads((out / "manifest.json").read_text())["directions"]
    tolerance = math.radians(settings["tolerance_deg"])
    checked = 0
    for row in table.to_pylist():
        assert math.isclose(row["reachability_index"], len(row["directions_reached"]) / row["directions"])
        p = np.array([row["x_mm"], row["y_mm"], row["z_mm"]]) * 1e-3
        for j, q in zip(row["directions_reached"], row["q_rad"]):
            q = np.asarray(q)
            X = free.tip_transform(q)
            assert np.linalg.norm(X.translation() - p) <= sc.solver.tolerance_mm * 1e-3 + 1e-12
            axis_W = X.rotation().matrix() @ arm.tool_axis
            angle = math.acos(np.clip(axis_W @ directions[j], -1.0, 1.0))
            assert angle <= tolerance + APPROACH_SLACK_RAD  # the acceptance's documented slack (1e-8 rad)
            assert np.all(q >= arm.q_lower - 1e-9) and np.all(q <= arm.q_upper + 1e-9)
            distances = [d for _, _, d in verifier.distances(q)]
            assert min(distances) >= clearance_m - 1e-9
            if verifier.self_collision:
                assert all(d >= 0 for _, _, d in verifier.self_distances(q))
            checked += 1
    return checked


def test_fibonacci_directions_are_unit_and_evenly_spread():
    """The N directions are unit vectors whose nearest neighbours are all about as far apart."""
    d = fibonacci_directions(26)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    cos = d @ d.T
    np.fill_diagonal(cos, -1)
    nearest = np.degrees(np.arccos(cos.max(axis=1)))
    assert nearest.min() > 0.6 * nearest.max()
    assert np.linalg.norm(d.mean(axis=0)) < 0.05  # no side of the sphere favoured


def test_cone_directions_stay_in_the_cone_and_tool_frames_point_the_tool_along_them():
    """Every cone direction is within the half-angle; every roll's frame turns the tool axis onto it."""
    s = DirectionSettings(12, 5.0, cone_axis=(0, 0, -2), cone_half_angle_deg=40)
    d = s.vectors()
    assert np.all(np.degrees(np.arccos(d @ np.array([0, 0, -1.0]))) <= 40 + 1e-9)
    for tool in (np.array([1.0, 0, 0]), np.array([0, 0, 1.0])):
        for R in tool_frames(d[3], tool, 3):
            assert np.allclose(R @ R.T, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
            assert np.allclose(R @ tool, d[3])


@pytest.mark.parametrize(
    "kwargs, flag",
    [
        (dict(count=0), "--directions"),
        (dict(count=4, tolerance_deg=0), "--direction-tolerance-deg"),
        (dict(count=4, cone_axis=(0, 0, 0)), "--cone"),
        (dict(count=4, tool_axis=(0, float("nan"), 1)), "--tool-axis"),
    ],
)
def test_bad_direction_settings_are_refused_naming_the_flag(kwargs, flag):
    """A bad count, tolerance, cone or tool axis raises an InputError naming its flag."""
    with pytest.raises(InputError) as e:
        DirectionSettings(**kwargs)
    assert e.value.field == flag


def test_every_claim_is_verified_independently(fig13, serial):
    """Each reached pair's joints put the tool at the point, the axis within T, and keep the clearance."""
    out, table = serial
    assert _verify_claims(fig13, out, table) > 0
    assert set(table.column("status").to_pylist()) <= {"solved", "not_reached", "infeasible", "unreachable"}


def test_seeds_are_recorded_per_pair_and_the_stages_named(serial):
    """Rows record the N seeds of their pairs (SeedSequence([seed, point])) and each claim's stage."""
    out, table = serial
    seed = json.loads((out / "manifest.json").read_text())["seed"]
    for row in table.to_pylist():
        assert row["seeds"] == pair_seeds(seed, row["point"], row["directions"])
        assert set(row["stage"]) <= {"lm", "snopt"} and len(row["stage"]) == len(row["directions_reached"])


def test_two_workers_give_exactly_the_serial_map(fig13, serial, tmp_path):
    """The same map on a local 2-worker Dask cluster equals the serial one row for row."""
    map_capability(fig13, SETTINGS, CAPABILITY, out_dir=tmp_path, workers=2, progress=False)
    assert _rows(read_capability(tmp_path)).equals(_rows(serial[1]))


def test_a_stopped_map_resumes_to_the_full_map_and_other_arguments_are_refused(fig13, serial, tmp_path):
    """One chunk now, the rest on a re-run: the full map; other directions into that folder are refused."""
    _, s = map_capability(fig13, SETTINGS, CAPABILITY, out_dir=tmp_path, workers=0, max_chunks=1, progress=False)
    assert not s.complete and s.computed == 1
    _, s = map_capability(fig13, SETTINGS, CAPABILITY, out_dir=tmp_path, workers=0, progress=False)
    assert s.complete and s.skipped == 1
    assert _rows(read_capability(tmp_path)).equals(_rows(serial[1]))
    other = CapabilitySettings(DirectionSettings(6, 15.0), snopt_attempts=1)
    with pytest.raises(InputError, match="other arguments"):
        map_capability(fig13, SETTINGS, other, out_dir=tmp_path, workers=0, progress=False)


def test_a_model_arm_with_its_own_tool_axis_verifies(tmp_path):
    """The 7-DOF URDF arm among a ball, tool axis -x of tool0 by --tool-axis: every claim verified."""
    path = tmp_path / "arm7_ball.yaml"
    path.write_text(ARM7)
    src = scenario_source(str(path))
    settings = ReachSettings(region_mm=(300, 500, -200, 200, 300, 700), step_mm=200, chunk_points=9)
    capability = CapabilitySettings(DirectionSettings(6, 15.0, tool_axis=(-1, 0, 0)), snopt_attempts=1)
    job = plan_capability(src, settings, capability)
    assert np.allclose(job.source.load().load_arm().tool_axis, [-1, 0, 0])
    out = tmp_path / "map"
    map_capability(src, settings, capability, out_dir=out, workers=0, progress=False)
    table = read_capability(out)
    assert _verify_claims(job.source, out, table) > 0


def test_a_tool_axis_other_than_its_last_link_is_refused_for_the_papers_arm(fig13):
    """The paper's arm's tool axis is its last link: another --tool-axis is an InputError naming the flag."""
    with pytest.raises(InputError) as e:
        plan_capability(fig13, SETTINGS, CapabilitySettings(DirectionSettings(4, tool_axis=(0, 0, 1))))
    assert e.value.field == "--tool-axis"


def test_cli_capability_map_writes_the_table_pictures_and_the_needles(tmp_path, capsys, monkeypatch):
    """``hyperik reach --directions`` prints the index, writes directions.json, index slices and the 3-D view."""
    import drake_hyperik.report._views as views

    made = []
    monkeypatch.setattr(views, "get_meshcat", lambda get=views.get_meshcat: made.append(get()) or made[-1])
    out = tmp_path / "cap"
    argv = [
        "reach",
        "snake_clutter",
        "--directions",
        "6",
        "--region-mm",
        "70",
        "90",
        "-20",
        "20",
        "0",
        "20",
        "--step-mm",
        "20",
        "--workers",
        "0",
        "--out",
        str(out),
        "--needles-at-mm",
        "90",
        "20",
        "20",
    ]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "reachability index" in text and "pairs/s" in text
    for name in ("directions.json", "index_z.png", "index_y.png", "map.html"):
        assert (out / name).is_file()
    assert made[-1].HasPath("/drake/needles")  # the view written holds the needles
    assert main(["reach", "snake_clutter", "--cone", "0", "0", "1", "30"]) == 2
    assert "--directions" in capsys.readouterr().err
