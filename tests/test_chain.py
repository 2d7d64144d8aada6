"""KinematicChain: numpy kinematics of a loaded model equal Drake's."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.planning import RobotDiagramBuilder

from drake_hyperik.arm._chain import KinematicChain
from drake_hyperik.arm._model_file import ModelFileSpec, load_model_file

URDF = Path(__file__).resolve().parent.parent / "urdf"
MODELS = ("snake_revolute_pairs", "snake_universal", "arm7_tool")
OFFSET = (0.01, -0.02, 0.03)
TOL = 1e-12


def _chain(name, **spec):
    builder = RobotDiagramBuilder()
    loaded = load_model_file(ModelFileSpec(URDF / f"{name}.urdf", tip_frame="tool0", **spec), builder)
    plant = builder.plant()
    return plant, loaded, KinematicChain.from_loaded(plant, loaded)


def _random_q(chain, count, seed=0):
    return np.random.default_rng(seed).uniform(-1.5, 1.5, (count, chain.num_positions))


def _drake_tool(plant, context, q):
    plant.SetPositions(context, q)
    X = plant.CalcRelativeTransform(context, plant.world_frame(), plant.GetFrameByName("tool0"))
    return X.translation() + X.rotation().matrix() @ np.array(OFFSET), X.rotation().matrix()


@pytest.mark.parametrize("name", MODELS)
def test_tip_pose_equals_drake(name):
    """On 200 random configurations the numpy tool pose equals Drake's to 1e-12."""
    plant, _, chain = _chain(name, tip_offset_m=OFFSET)
    context = plant.CreateDefaultContext()
    q = _random_q(chain, 200)
    positions, rotations = chain.tip_pose(q)
    for qk, p, R in zip(q, positions, rotations):
        p_drake, R_drake = _drake_tool(plant, context, qk)
        assert np.abs(p - p_drake).max() < TOL and np.abs(R - R_drake).max() < TOL
    np.testing.assert_array_equal(chain.tip_position(q), positions)


@pytest.mark.parametrize("name", MODELS)
def test_jacobian_equals_drake(name):
    """The 6 x n Jacobian (translation rows first) equals Drake's spatial Jacobian."""
    plant, _, chain = _chain(name, tip_offset_m=OFFSET)
    context = plant.CreateDefaultContext()
    for q in _random_q(chain, 5, seed=1):
        plant.SetPositions(context, q)
        world = plant.world_frame()
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kQDot, plant.GetFrameByName("tool0"), np.array(OFFSET), world, world
        )
        np.testing.assert_allclose(chain.jacobian(q), np.vstack([J[3:], J[:3]]), atol=TOL)


def test_revolute_pair_snake_equals_universal_snake():
    """The plain-URDF snake and the drake:universal snake agree for the same q."""
    _, loaded_pairs, pairs = _chain("snake_revolute_pairs")
    _, loaded_universal, universal = _chain("snake_universal")
    # q maps one to one: (yaw0, pitch_k, yaw_k ...) == (yaw0, u_k[0], u_k[1] ...).
    assert loaded_pairs.position_indices == loaded_universal.position_indices
    q = _random_q(pairs, 200, seed=2)
    p1, R1 = pairs.tip_pose(q)
    p2, R2 = universal.tip_pose(q)
    assert np.abs(p1 - p2).max() < TOL and np.abs(R1 - R2).max() < TOL
    # Joint origins agree too (each pitch/yaw pair shares one origin).
    points = pairs.link_points(q)
    np.testing.assert_allclose(points[:, [0] + list(range(2, 14, 2)) + [13]], universal.link_points(q), atol=TOL)


def test_link_points_are_drake_joint_origins():
    """link_points gives every chain joint's child-frame origin and the tool point."""
    plant, loaded, chain = _chain("arm7_tool")
    context = plant.CreateDefaultContext()
    q = _random_q(chain, 3, seed=3)
    points = chain.link_points(q)
    assert points.shape == (3, 8, 3)
    for qk, pk in zip(q, points):
        plant.SetPositions(context, qk)
        for name, p in zip(loaded.joint_names, pk):
            frame = plant.GetJointByName(name).frame_on_child()
            X = plant.CalcRelativeTransform(context, plant.world_frame(), frame)
            np.testing.assert_allclose(p, X.translation(), atol=TOL)
    assert chain.link_points(q, samples_per_link=3).shape == (3, 7 * 4 + 1, 3)


def test_chain_q_selects_plant_positions():
    """chain_q picks the chain's columns out of a full plant q."""
    plant, loaded, chain = _chain("arm7_tool")
    q_plant = np.arange(plant.num_positions(), dtype=float)
    np.testing.assert_array_equal(chain.chain_q(q_plant), list(loaded.position_indices))


def test_bad_batch_shape_is_refused():
    """A q batch with the wrong number of columns raises ValueError."""
    _, _, chain = _chain("arm7_tool")
    with pytest.raises(ValueError):
        chain.tip_pose(np.zeros((2, 6)))


def test_base_mid_arm_holds_upstream_joints():
    """With base_frame mid-arm, upstream joints are held at defaults and FK still equals Drake."""
    plant, loaded, chain = _chain("arm7_tool", base_frame="link3", tip_offset_m=OFFSET)
    assert loaded.joint_names == ("joint4", "joint5", "joint6", "joint7")
    assert loaded.held_joint_names == ("joint1", "joint2", "joint3")
    assert loaded.welded_to_world == "base_link"
    context = plant.CreateDefaultContext()
    q_default = plant.GetPositions(context)
    for qk in _random_q(chain, 20, seed=4):
        q = q_default.copy()
        q[list(chain.position_indices)] = qk
        p_drake, _ = _drake_tool(plant, context, q)
        assert np.abs(chain.tip_position(qk)[0] - p_drake).max() < TOL
