"""The Drake plant of the arm (arm.plant): forward kinematics equal the D-H model, obstacles welded, filters applied."""

import math

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, tip_position
from drake_hyperik.arm._plant import (
    build_model,
    exclude_collisions_within,
    position_names,
)
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import build_scene


def test_universal_joints_give_two_positions_each_in_drakes_order(paper_model):
    """A universal joint contributes two named positions (``_qx``, ``_qy``) and the base revolute one."""
    names = position_names(paper_model.plant)
    assert len(names) == paper_model.num_positions == PAPER_ARM.num_positions
    assert names == paper_model.joint_names
    assert sum(n.endswith("_qx") for n in names) == sum(n.endswith("_qy") for n in names) == PAPER_ARM.modules


def test_obstacles_are_welded_with_one_collision_geometry_each():
    """Every obstacle solid is registered on the world body with a collision geometry id of its own."""
    scene = build_scene(
        [
            ObstacleConfig(name="ball", kind="sphere", position_mm=[34, 0, 32], radius_mm=7),
            ObstacleConfig(name="block", kind="box", position_mm=[0, 40, 20], size_mm=[5, 5, 5]),
        ]
    )
    model = build_model(PAPER_ARM, scene.exact_geometry())
    assert len(model.obstacle_geometry_ids) == len(set(model.obstacle_geometry_ids)) == 2
    inspector = model.scene_graph.model_inspector()
    world = model.plant.GetBodyFrameIdOrThrow(model.plant.world_body().index())
    assert all(inspector.GetFrameId(g) == world for g in model.obstacle_geometry_ids)


def test_excluded_geometries_are_never_reported_in_contact():
    """After exclude_collisions_within on every geometry, a sphere through two links is in contact with none."""
    from pydrake.geometry import Role

    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[40, 0, 20], radius_mm=5)])
    model = build_model(PAPER_ARM, scene.exact_geometry())

    def contacts():  # at q = 0 the arm runs along x at z = 20 mm, through the ball
        return model.query_object(np.zeros(model.num_positions)).ComputeSignedDistancePairwiseClosestPoints(0.0)

    assert len(contacts()) >= 2 and all(p.distance < 0 for p in contacts())  # two links and their joint ball
    exclude_collisions_within(model, model.scene_graph.model_inspector().GetAllGeometryIds(Role.kProximity))
    assert contacts() == []


def test_drake_fk_matches_dh_reference(paper_model):
    """Drake forward kinematics equals the numpy D-H implementation on 1000 random configurations."""
    rng = np.random.default_rng(0)
    q = rng.uniform(-2 * math.pi, 2 * math.pi, (1000, 9))
    p_dh = tip_position(PAPER_ARM, q)
    worst = max(np.linalg.norm(paper_model.tip_position(qi) - pi) for qi, pi in zip(q, p_dh))
    assert worst < 1e-12


@pytest.mark.parametrize("modules", [1, 2, 8])
def test_drake_fk_matches_dh_for_other_module_counts(modules):
    """The generated plant matches the D-H model for any number of universal joints."""
    from drake_hyperik.arm._plant import build_model

    arm = ArmSpec(modules=modules, link_lengths_m=tuple(0.01 + 0.005 * k for k in range(modules + 1)))
    model = build_model(arm)
    assert model.num_positions == 2 * modules + 1
    rng = np.random.default_rng(modules)
    for q in rng.uniform(-4, 4, (50, arm.num_positions)):
        assert np.linalg.norm(model.tip_position(q) - tip_position(arm, q)) < 1e-12
