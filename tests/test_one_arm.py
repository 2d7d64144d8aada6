"""One arm: the paper's arm loaded from its URDF file as a user's model gives the same answers as the built-in arm."""

import numpy as np
import pytest
import yaml

from drake_hyperik.app._run import run_scenario
from drake_hyperik.arm._kinematics import PAPER_ARM, joint_centres, tip_position
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._plant import build_model
from drake_hyperik.resources import bundled_scenarios, urdf_dir
from drake_hyperik.scenario._load import load_scenario

DEFAULT_ARM = {"modules": 4, "link_lengths_mm": [20]}


def _paper_scenarios():
    out = []
    for path in bundled_scenarios():
        raw = yaml.safe_load(path.read_text())
        if raw.get("arm", DEFAULT_ARM) == DEFAULT_ARM:
            out.append(path)
    return out


def test_the_arm_read_from_the_plant_equals_the_dh_reference():
    """Tip position and link skeleton of the paper's arm read from its plant equal the D-H model (Eq. 2) to 1e-15 m."""
    arm = build_model(PAPER_ARM).arm
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (50, arm.num_positions))
    assert np.abs(arm.tip_position(q) - tip_position(PAPER_ARM, q)).max() < 1e-15
    assert np.abs(arm.joint_centres(q) - joint_centres(PAPER_ARM, q)).max() < 1e-15
    assert arm.reach_m == pytest.approx(PAPER_ARM.reach_m) and np.allclose(arm.shoulder_m, PAPER_ARM.shoulder_m)


def test_the_bundled_urdf_is_the_generated_arm():
    """urdf/hyper9.urdf read as a user's file is the same arm: joint names, limits, reach and shoulder."""
    built = build_model(PAPER_ARM).arm
    loaded = build_model(ModelFileSpec(urdf_dir() / "hyper9.urdf", tip_frame="tip", tool_axis=(1, 0, 0))).arm
    assert built.joint_names == loaded.joint_names
    assert np.array_equal(built.q_lower, loaded.q_lower) and np.array_equal(built.q_upper, loaded.q_upper)
    assert built.reach_m == loaded.reach_m and np.array_equal(built.shoulder_m, loaded.shoulder_m)
    assert np.array_equal(built.tool_axis, loaded.tool_axis)


def _targets(res):
    return [(t["success"], t["status"], np.round(t.get("q_rad", []), 9).tolist()) for t in res["targets"]]


@pytest.mark.parametrize("path", _paper_scenarios(), ids=lambda p: p.stem)
def test_every_paper_scenario_gives_the_same_answers_with_the_arm_as_a_model_file(path, tmp_path):
    """Each bundled scenario of the paper's arm, run again with arm.model = urdf/hyper9.urdf, gives the same answers.

    The paper's penalty path method (seconds per path) is compared on fig20_chamber alone; elsewhere both
    runs skip it, and every other method is compared.
    """
    raw = yaml.safe_load(path.read_text())
    if path.stem != "fig20_chamber":
        for p in raw.get("paths", []):
            p["penalty_method"] = False
    same = tmp_path / f"built_{path.name}"
    same.write_text(yaml.safe_dump(raw))
    raw["arm"] = {"model": str(urdf_dir() / "hyper9.urdf"), "tip_frame": "tip", "tool_axis": [1, 0, 0]}
    raw.setdefault("collision", {})["self_collision"] = False  # as the built-in arm (the paper has none)
    model_file = tmp_path / path.name
    model_file.write_text(yaml.safe_dump(raw))
    built = run_scenario(
        load_scenario(same), name="built", out_dir=tmp_path / "built", html=False, quick=True, plots=False
    )
    loaded = run_scenario(
        load_scenario(model_file), name="model", out_dir=tmp_path / "model", html=False, quick=True, plots=False
    )
    assert _targets(built) == _targets(loaded)
    assert [m["distinct_solutions"] for m in built.get("multistart", [])] == [
        m["distinct_solutions"] for m in loaded.get("multistart", [])
    ]
    for a, b in zip(built.get("paths", []), loaded.get("paths", [])):
        assert a.get("methods", {}).keys() == b.get("methods", {}).keys()
        for method in a.get("methods", {}):
            ma, mb = a["methods"][method], b["methods"][method]
            assert ma.get("success") == mb.get("success"), method
    assert len(built.get("paths", [])) == len(loaded.get("paths", []))
