"""A user's ROS-style arm end to end: URDF with package:// STL meshes, from a scenario file and from `hyperik ik`."""

import json

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant

from drake_hyperik.app._cli import main

AXES = ("0 0 1", "0 1 0", "0 1 0", "0 0 1", "0 1 0", "0 0 1")


def _urdf(meshes: bool = True) -> str:
    links = ['<link name="base_link"/>']
    joints = []
    for k, axis in enumerate(AXES, 1):
        mesh = '<geometry><mesh filename="package://my_arm_support/meshes/link.stl"/></geometry>'
        geometry = f"<visual>{mesh}</visual><collision>{mesh}</collision>" if meshes else ""
        links.append(
            f'<link name="l{k}"><inertial><mass value="0.5"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" '
            f'ixy="0" ixz="0" iyz="0"/></inertial>{geometry}</link>'
        )
        parent = "base_link" if k == 1 else f"l{k - 1}"
        z = 0.0 if k == 1 else 0.1
        joints.append(
            f'<joint name="j{k}" type="revolute"><parent link="{parent}"/><child link="l{k}"/>'
            f'<origin xyz="0 0 {z}"/><axis xyz="{axis}"/><limit lower="-3" upper="3"/></joint>'
        )
    links.append('<link name="tool0"/>')
    joints.append(
        '<joint name="tool" type="fixed"><parent link="l6"/><child link="tool0"/><origin xyz="0 0 0.05"/></joint>'
    )
    return '<?xml version="1.0"?>\n<robot name="my_arm">' + "".join(links + joints) + "</robot>\n"


@pytest.fixture()
def workspace(tmp_path):
    """A package folder with an STL mesh and a URDF naming it by package://, and a scenario folder beside it."""
    trimesh = pytest.importorskip("trimesh")
    support = tmp_path / "my_arm_support"
    (support / "meshes").mkdir(parents=True)
    mesh = trimesh.creation.cylinder(radius=0.01, height=0.08)
    mesh.apply_translation([0, 0, 0.05])
    mesh.export(str(support / "meshes" / "link.stl"))
    (support / "urdf").mkdir()
    (support / "urdf" / "my_arm.urdf").write_text(_urdf())
    (tmp_path / "cell").mkdir()
    return tmp_path


def _pose_of(q):
    """The tool0 pose at q by plain Drake on the same chain (the user's own check; meshes play no part in FK)."""
    plant = MultibodyPlant(0.0)
    Parser(plant).AddModelsFromString(_urdf(meshes=False), "urdf")
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link"))
    plant.Finalize()
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, q)
    return plant.GetFrameByName("tool0").CalcPoseInWorld(ctx)


def test_scenario_with_package_stl_meshes_runs_verified_free_and_in_clutter(workspace):
    """A scenario naming a package:// STL arm solves positions and poses among obstacles, verified."""
    q = np.array([0.3, 0.5, -0.4, 0.2, 0.6, -0.3])
    X = _pose_of(q)
    p_mm = (X.translation() * 1000).round(3).tolist()
    rpy = np.degrees(RollPitchYaw(X.rotation()).vector()).round(4).tolist()
    scenario = workspace / "cell" / "cell.yaml"
    scenario.write_text(
        "arm: {model: ../my_arm_support/urdf/my_arm.urdf, package_paths: {my_arm_support: ../my_arm_support}, "
        "tip_frame: tool0}\n"
        f"poses: [{{position_mm: {p_mm}, rpy_deg: {rpy}, orientation_tolerance_deg: 0.01}}]\n"
        f"targets_mm: [{p_mm}]\n"
        "obstacles: [{name: ball, kind: sphere, radius_mm: 20, position_mm: [-250, -250, 150]}]\n"
        "seed: 3\n"
    )
    out = workspace / "out"
    assert main(["run", str(scenario), "--out", str(out), "--no-html"]) == 0
    res = json.loads((out / "cell" / "results.json").read_text())
    entries = res.get("targets", []) + res.get("poses", [])
    assert entries and all(e["success"] for e in entries)
    for e in entries:
        assert e["error_mm"] <= 1e-6 and e["joint_names"][:6] == [f"j{k}" for k in range(1, 7)]
        X_got = _pose_of(np.array(e["q_rad"]))
        assert np.linalg.norm(X_got.translation() * 1000 - p_mm) <= 1e-6
    text = json.dumps(res)
    assert "converted" in text  # the STL meshes were converted, and the result says so


def test_hyperik_ik_solves_a_pose_of_the_package_arm(workspace, capsys):
    """`hyperik ik --model ... --package-path ... --rpy-deg ...` reaches the pose within both tolerances."""
    q = np.array([-0.4, 0.3, 0.5, -0.2, 0.4, 0.1])
    X = _pose_of(q)
    p_mm = [f"{v:.4f}" for v in X.translation() * 1000]
    rpy = [f"{v:.5f}" for v in np.degrees(RollPitchYaw(X.rotation()).vector())]
    code = main(
        [
            "ik",
            "--model",
            str(workspace / "my_arm_support" / "urdf" / "my_arm.urdf"),
            "--package-path",
            f"my_arm_support={workspace / 'my_arm_support'}",
            "--tip-frame",
            "tool0",
            "--target-mm",
            *p_mm,
            "--rpy-deg",
            *rpy,
            "--json",
        ]
    )
    out = capsys.readouterr().out
    assert code == 0, out
    (entry,) = json.loads(out)["results"]
    assert entry["success"] and entry["error_mm"] <= 1e-6
    X_got = _pose_of(np.array(entry["q_rad"]))
    assert np.linalg.norm(X_got.translation() * 1000 - np.array(p_mm, dtype=float)) <= 1e-6
    angle = np.degrees(np.linalg.norm(RollPitchYaw(X_got.rotation().inverse() @ X.rotation()).vector()))
    assert angle <= 0.011
