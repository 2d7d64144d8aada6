"""A Drake user's own diagram: their robot among their environment's geometry, solved and verified in place."""

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction
from pydrake.planning import RobotDiagramBuilder

from drake_hyperik.arm._own_plant import model_from_plant
from drake_hyperik.ik._acceptance import Task, accept
from drake_hyperik.ik._clutter import ClutterOptions, build_clutter
from drake_hyperik.ik._multistart import MultiStartOptions, multistart
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._tasks import line_path
from drake_hyperik.resources import urdf_dir

BALL = np.array([0.3, -0.35, 0.7])


def _diagram():
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    (arm,) = builder.parser().AddModels(str(urdf_dir() / "arm7_tool.urdf"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", arm), RigidTransform())
    plant.RegisterCollisionGeometry(
        plant.world_body(), RigidTransform(BALL), Sphere(0.09), "ball", CoulombFriction(1.0, 1.0)
    )
    plant.Finalize()
    diagram = builder.Build()
    return diagram, plant


def test_a_users_diagram_is_an_arm_with_its_environment_as_obstacles():
    """model_from_plant reads the chain's 7 positions, and the environment's ball is the one obstacle geometry."""
    diagram, plant = _diagram()
    model = model_from_plant(diagram, plant.GetFrameByName("base_link"), plant.GetFrameByName("tool0"))
    assert model.arm.dof == 7 and model.arm.source is None
    assert len(model.obstacle_geometry_ids) == 1


def test_ik_multistart_and_paths_run_inside_the_users_diagram():
    """IK, a multi-start and a path with redundancy resolution run on the user's plant, each answer verified by its FK."""
    diagram, plant = _diagram()
    model = model_from_plant(diagram, plant.GetFrameByName("base_link"), plant.GetFrameByName("tool0"))
    p = np.array([0.5, 0.2, 0.5])
    r = solve_ik(model, p, seed=0)
    assert r.success and model.position_error_m(r.q, p) <= 1e-9
    ms = multistart(model, p, options=MultiStartOptions(starts=6), seed=1)
    assert len(ms.solutions) >= 2 and all(model.position_error_m(s.q, p) <= 1e-9 for s in ms.solutions)
    path = line_path(p, p + np.array([0.0, 0.1, 0.0]), 10)
    sol = solve_path(model, path, q_home=r.q)
    assert sol.complete and all(model.position_error_m(q, w) <= 1e-9 for q, w in zip(sol.q, path.waypoints_m))


def test_clutter_ik_in_the_users_scene_keeps_the_clearance_from_its_own_geometry():
    """Among the user's own obstacle, answers keep the clearance asked by exact SceneGraph distance in their plant."""
    diagram, plant = _diagram()
    model = model_from_plant(diagram, plant.GetFrameByName("base_link"), plant.GetFrameByName("tool0"))
    clutter = build_clutter(model, None, ClutterOptions(geometry="exact", clearance_m=0.01, self_collision=True))
    p = BALL + np.array([0.0, 0.0, 0.12])  # just above the ball
    r = clutter.solve(p, seed=0)
    assert r.success, r.reason
    ok, figures = accept(model, r.q, Task(p, clearance_m=0.01), clutter.verifier)
    assert ok and figures["min_distance_mm"] >= 10 - 1e-6
    # independent of the verifier: the sampled tool point keeps the ball's radius plus the clearance
    assert np.linalg.norm(model.tip_position(r.q) - BALL) >= 0.09 + 0.01 - 1e-9
