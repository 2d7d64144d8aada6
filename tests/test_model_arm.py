"""Bring your own arm: IK on an ArmModel built from a model file, positions and 6-D poses."""

from pathlib import Path

import numpy as np
import pytest

from drake_hyperik.arm.kinematics import PAPER_ARM
from drake_hyperik.arm.model_arm import build_model_from_file
from drake_hyperik.arm.model_file import ModelFileSpec
from drake_hyperik.arm.plant import build_model
from drake_hyperik.ik.program import IkOptions
from drake_hyperik.ik.solve import solve_ik

URDF = Path(__file__).resolve().parent.parent / "urdf"
INERTIA = ('<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" '
           'ixz="0" iyz="0"/></inertial>')


@pytest.fixture(scope="module")
def hyper9():
    return build_model_from_file(ModelFileSpec(URDF / "hyper9.urdf", tip_frame="ee"))


@pytest.fixture(scope="module")
def arm7():
    return build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0"))


def _branch_urdf(tmp_path):
    """Three chain joints and a side joint off the chain (held)."""
    links = "".join(f'<link name="{n}">{INERTIA}</link>' for n in ("l1", "l2", "l3", "side"))
    joints = (
        '<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>'
        '<joint name="side_joint" type="revolute"><parent link="l1"/><child link="side"/>'
        '<origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-1" upper="1"/></joint>'
        '<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/></joint>'
        '<joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/></joint>')
    path = tmp_path / "branch.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="b"><link name="base"/>{links}{joints}</robot>')
    return path


def test_hyper9_file_matches_the_built_in_arm(hyper9):
    """hyper9.urdf with tip frame ee has the built-in arm's positions, names and FK."""
    built_in = build_model(PAPER_ARM)
    assert hyper9.joint_names == built_in.joint_names
    assert hyper9.arm.num_joints == 9 and not hyper9.arm.has_limits
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, 9)
    np.testing.assert_allclose(hyper9.ee_position(q), built_in.ee_position(q), atol=1e-15)
    assert hyper9.arm.reach_m >= built_in.arm.reach_m


@pytest.mark.parametrize("solver", ["snopt", "ipopt", "nelder-mead"])
def test_hyper9_file_gives_the_built_in_answer(hyper9, solver):
    """From the same start, every solver reaches the same verified q on the file arm as on the built-in one."""
    built_in = build_model(PAPER_ARM)
    p = np.array([0.018, 0.018, 0.020])
    q0 = np.full(9, 0.3)
    options = IkOptions(solver=solver)
    from_file = solve_ik(hyper9, p, options=options, q_seed=q0)
    reference = solve_ik(built_in, p, options=options, q_seed=q0)
    assert from_file.success and reference.success
    assert hyper9.position_error_m(from_file.q, p) <= 1e-9
    np.testing.assert_allclose(hyper9.ee_position(from_file.q), built_in.ee_position(reference.q), atol=1e-12)
    if solver == "snopt":
        np.testing.assert_allclose(from_file.q, reference.q, atol=1e-9)


def test_arm7_position_ik_respects_the_file_limits(arm7):
    """Position IK on the 7-DOF file arm is verified by Drake FK and stays within the URDF's limits."""
    p = np.array([0.4, 0.3, 0.6])
    r = solve_ik(arm7, p, options=IkOptions(solver="snopt"), seed=1)
    assert r.success and r.error_m <= 1e-9
    assert arm7.position_error_m(r.q, p) <= 1e-9
    assert np.all(r.q >= arm7.arm.q_lower) and np.all(r.q <= arm7.arm.q_upper)
    assert arm7.arm.distance_to_workspace_m(np.array([0.0, 0.0, 10.0])) > 0


@pytest.mark.parametrize("solver", ["snopt", "nelder-mead"])
def test_joints_off_the_chain_are_held_at_their_defaults(tmp_path, solver):
    """A joint off the chain gets equal bounds at its default and never moves during IK."""
    model = build_model_from_file(ModelFileSpec(_branch_urdf(tmp_path), tip_frame="l3",
                                                tip_offset_m=(0.0, 0.0, 0.1)))
    assert model.joint_names == ("j1", "side_joint", "j2", "j3")
    assert model.arm.chain_indices == (0, 2, 3)
    assert model.arm.q_lower[1] == model.arm.q_upper[1] == 0.0
    p = np.array([0.1, 0.05, 0.2])
    r = solve_ik(model, p, options=IkOptions(solver=solver))
    assert r.success and r.q[1] == 0.0
    assert model.position_error_m(r.q, p) <= 1e-9


def test_results_carry_joint_names_in_position_order(arm7):
    """An IK result of a file arm names each entry of q_rad after the model's joints."""
    r = solve_ik(arm7, np.array([0.4, 0.3, 0.6]), options=IkOptions(solver="ipopt"), seed=2)
    out = r.to_json()
    assert out["joint_names"] == [f"joint{k}" for k in range(1, 8)]
    assert len(out["q_rad"]) == len(out["joint_names"])
