"""The generated URDF parses in Drake with universal joints, and the checked-in files are current."""

from pathlib import Path

import pytest
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import JointIndex
from pydrake.systems.framework import DiagramBuilder

from drake_hyperik.arm._kinematics import ArmSpec
from drake_hyperik.arm._urdf import arm_urdf, urdf_filename

URDF_DIR = Path(__file__).resolve().parent.parent / "urdf"


@pytest.mark.parametrize("modules", [4, 8, 16, 32])
def test_checked_in_urdf_is_regenerated_identically(modules):
    """urdf/hyper{9,17,33,65}.urdf equal what the generator writes today."""
    arm = ArmSpec.uniform(modules)
    path = URDF_DIR / urdf_filename(arm)
    assert path.read_text() == arm_urdf(arm)


@pytest.mark.parametrize("modules", [1, 4, 32])
def test_urdf_parses_with_universal_joints(modules):
    """Drake parses the URDF into one revolute joint, N UniversalJoints and a tip frame, base welded."""
    arm = ArmSpec.uniform(modules)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    Parser(plant).AddModelsFromString(arm_urdf(arm), "urdf")
    plant.Finalize()
    types = [plant.get_joint(JointIndex(i)).type_name() for i in range(plant.num_joints())]
    assert types.count("universal") == modules
    assert types.count("revolute") == 1
    assert types.count("weld") == 1
    assert plant.num_positions() == 2 * modules + 1
    assert plant.HasFrameNamed("tip")
    assert plant.num_collision_geometries() == modules + 1 + (modules == 1)  # one shape per link (+ a joint ball)


def test_plain_urdf_universal_joint_is_refused():
    """Drake's parser refuses <joint kind="universal"> (only the drake:joint extension works)."""
    text = arm_urdf(ArmSpec.uniform(1)).replace("<drake:joint", "<joint").replace("</drake:joint>", "</joint>")
    plant = MultibodyPlant(0.0)
    with pytest.raises(Exception):
        Parser(plant).AddModelsFromString(text, "urdf")
        plant.Finalize()
