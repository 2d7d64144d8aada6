"""The arm as a Drake ``MultibodyPlant`` (and ``SceneGraph``), with obstacles welded to the world.

``build_model`` parses the generated URDF into a ``RobotDiagram``; obstacle
geometry (``scene.shapes.ObstacleGeometry``: a name, a pydrake ``Shape`` and its pose in the
world) is registered on the world body before the plant is finalised, so
``InverseKinematics`` distance constraints and the exact SceneGraph distance
queries of verification see the same scene.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction
from pydrake.planning import RobotDiagramBuilder

from drake_hyperik.arm.kinematics import ArmSpec
from drake_hyperik.arm.urdf import EE_FRAME, arm_urdf, joint_names, link_name

__all__ = ["ArmModel", "build_model", "register_obstacles", "position_names", "exclude_collisions_within"]


class ArmModel:
    """A finalised plant of the arm, its scene, and a context to evaluate it.

    Attributes:
        arm: The arm description.
        diagram: The ``RobotDiagram`` (plant + scene graph).
        plant: The ``MultibodyPlant``; positions are the paper's theta (rad).
        scene_graph: The ``SceneGraph``.
        ee: The end-effector frame.
        joint_names: One name per position, in Drake's order (``position_names``).
        context: A diagram context owned by this model.
        plant_context: The plant's sub-context of ``context``.
        obstacles: The obstacle geometry registered in the scene.
    """

    def __init__(self, arm: ArmSpec, obstacles: Sequence = ()):
        self.arm = arm
        self.obstacles = tuple(obstacles)
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        builder.parser().AddModelsFromString(arm_urdf(arm), "urdf")
        if arm.has_limits:
            lo, hi = arm.q_lower, arm.q_upper
            start = 0
            for name in joint_names(arm):
                joint = plant.GetJointByName(name)
                k = joint.num_positions()
                joint.set_position_limits(lo[start : start + k], hi[start : start + k])
                start += k
        self.obstacle_geometry_ids = register_obstacles(plant, self.obstacles)
        plant.Finalize()
        self.diagram = builder.Build()
        self.plant = plant
        self.scene_graph = self.diagram.scene_graph()
        self.ee = plant.GetFrameByName(EE_FRAME)
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyContextFromRoot(self.context)
        self.link_bodies = [plant.GetBodyByName(link_name(k + 1)) for k in range(arm.num_links)]
        self.joint_names = position_names(plant)

    @property
    def num_positions(self) -> int:
        return self.plant.num_positions()

    def ee_position(self, q: np.ndarray) -> np.ndarray:
        """End-effector position p_WE (m) by Drake forward kinematics."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))
        return self.ee.CalcPoseInWorld(self.plant_context).translation().copy()

    def position_error_m(self, q: np.ndarray, p_W_target: np.ndarray) -> float:
        """Distance from the end-effector at ``q`` to the target (m), by Drake FK."""
        return float(np.linalg.norm(self.ee_position(q) - np.asarray(p_W_target, dtype=float)))

    def link_poses(self, q: np.ndarray) -> list[RigidTransform]:
        """World poses of the link bodies at ``q``."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))
        return [self.plant.EvalBodyPoseInWorld(self.plant_context, b) for b in self.link_bodies]

    def query_object(self, q: np.ndarray):
        """The SceneGraph query object at ``q`` (for exact distance queries)."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))
        return self.plant.get_geometry_query_input_port().Eval(self.plant_context)


def position_names(plant) -> tuple[str, ...]:
    """One name per position of a finalised ``plant``, in Drake's order (a universal
    joint ``u`` gives ``u_qx`` and ``u_qy``)."""
    return tuple(plant.GetPositionNames(add_model_instance_prefix=False, always_add_suffix=False))


def register_obstacles(plant, obstacles: Sequence) -> list:
    """Weld ``obstacles`` to the world of an unfinalised ``plant``; their collision geometry ids."""
    friction = CoulombFriction(1.0, 1.0)
    world = plant.world_body()
    ids = []
    for ob in obstacles:
        plant.RegisterVisualGeometry(world, ob.X_WG, ob.shape, ob.name, np.array(ob.rgba))
        if ob.collision:
            ids.append(plant.RegisterCollisionGeometry(world, ob.X_WG, ob.shape, ob.name, friction))
    return ids


def build_model(arm: ArmSpec, obstacles: Sequence = ()) -> ArmModel:
    """Build the Drake model of ``arm`` with ``obstacles`` welded to the world."""
    return ArmModel(arm, obstacles)


def exclude_collisions_within(model, geometry_ids) -> None:
    """Exclude every pair among ``geometry_ids`` from the collision queries of ``model.context``.

    ``model`` is any model with ``scene_graph`` and a root ``context`` (``ArmModel``,
    ``ModelFileArmModel``).
    """
    sg_context = model.scene_graph.GetMyMutableContextFromRoot(model.context)
    manager = model.scene_graph.collision_filter_manager(sg_context)
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(list(geometry_ids))))
