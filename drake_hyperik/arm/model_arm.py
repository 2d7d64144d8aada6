"""An ``ArmModel`` built from a user's model file (URDF/SDF) instead of an ``ArmSpec``.

:func:`build_model_from_file` loads the file with
:func:`~drake_hyperik.arm.model_file.add_model_file`, adds the tool point as a
fixed offset frame ``hyperik_tip`` on the tip frame (so ``model.ee`` is the
tool point, oriented as the tip frame), holds every joint off the chain at its
default position (equal lower and upper position limits), welds the
obstacles to the world and finalises the plant.

Its ``arm`` is a :class:`ModelArm`: the part of the ``ArmSpec`` interface the
IK stage uses (``num_joints``, ``q_lower``, ``q_upper``, ``has_limits``,
``reach_m``, ``shoulder_m``, ``distance_to_workspace_m``), over the plant's
whole position vector in Drake's order, so ``solve_ik``, ``build_ik`` and
``polish`` work on it unchanged.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.planning import RobotDiagramBuilder

from drake_hyperik.arm.chain import KinematicChain
from drake_hyperik.arm.model_file import LoadedChain, ModelFileSpec, add_model_file
from drake_hyperik.arm.plant import ArmModel, position_names, register_obstacles

__all__ = ["ModelArm", "ModelFileArmModel", "build_model_from_file", "TIP_FRAME"]

TIP_FRAME = "hyperik_tip"


@dataclass(frozen=True, eq=False)
class ModelArm:
    """The ``ArmSpec`` interface of an arm read from a model file (SI units).

    Attributes:
        file: The model file.
        joint_names: One name per plant position, in Drake's order (a
            universal joint ``u`` gives ``u_qx`` and ``u_qy``).
        chain_indices: Plant position indices of the chain's joints.
        q_lower: Lower position limits (rad or m), -inf where none; a held
            joint's lower and upper limits are its default position.
        q_upper: Upper position limits, likewise.
        shoulder_m: World position of the first chain joint (it stays put
            whatever q).
        reach_m: An upper bound of the tool point's distance from
            ``shoulder_m``: the sum of the distances between successive joint
            origins and the tool point, plus the prismatic joints' ranges
            (infinite when a prismatic joint has no limits).
        link_radius_m: Radius of the capsules given to links without collision
            geometry.
    """

    file: str
    joint_names: tuple[str, ...]
    chain_indices: tuple[int, ...]
    q_lower: np.ndarray
    q_upper: np.ndarray
    shoulder_m: np.ndarray
    reach_m: float
    link_radius_m: float

    @property
    def num_joints(self) -> int:
        """Number of plant positions (the chain's, plus any held joints')."""
        return len(self.joint_names)

    @property
    def has_limits(self) -> bool:
        """Whether any position has a finite limit (held joints count)."""
        return bool(np.any(np.isfinite(self.q_lower)) or np.any(np.isfinite(self.q_upper)))

    @property
    def held(self) -> np.ndarray:
        """Mask of the positions held at their defaults."""
        return self.q_lower == self.q_upper

    def distance_to_workspace_m(self, p_W: np.ndarray) -> float:
        """How far ``p_W`` lies outside the ball of radius ``reach_m`` about the shoulder."""
        r = float(np.linalg.norm(np.asarray(p_W, dtype=float) - self.shoulder_m))
        return max(0.0, r - self.reach_m)


class ModelFileArmModel(ArmModel):
    """A finalised plant of a model-file arm; the ``ArmModel`` interface.

    Attributes (besides ``ArmModel``'s):
        arm: The :class:`ModelArm`.
        loaded: The :class:`~drake_hyperik.arm.model_file.LoadedChain`
            (position indices and limits filled in).
        chain: The numpy :class:`~drake_hyperik.arm.chain.KinematicChain`
            from base frame to tool point.
        joint_names: ``arm.joint_names``.
        tip_frame: The model's tip frame (``ee`` is the tool point on it).
    """

    def __init__(self, spec: ModelFileSpec, obstacles: Sequence = ()):
        self.obstacles = tuple(obstacles)
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        loaded = add_model_file(spec, plant, builder.parser())
        tip = _frame(plant, loaded, loaded.tip_frame)
        self.ee = plant.AddFrame(FixedOffsetFrame(TIP_FRAME, tip, RigidTransform(loaded.tip_offset_m)))
        for name in loaded.held_joint_names:
            joint = _joint(plant, loaded, name)
            default = joint.default_positions()
            joint.set_position_limits(default, default)
        self.obstacle_geometry_ids = register_obstacles(plant, self.obstacles)
        plant.Finalize()
        self.loaded: LoadedChain = loaded.finalized(plant)
        self.diagram = builder.Build()
        self.plant = plant
        self.scene_graph = self.diagram.scene_graph()
        self.tip_frame = tip
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyContextFromRoot(self.context)
        self.chain = KinematicChain(plant, _frame(plant, self.loaded, self.loaded.base_frame), tip,
                                    self.loaded.tip_offset_m)
        self.link_bodies = _moving_bodies(plant, self.loaded)
        self.arm = _model_arm(plant, self.loaded, self.chain, spec)
        self.joint_names = self.arm.joint_names


def _frame(plant, loaded: LoadedChain, name: str):
    if name == "world":
        return plant.world_frame()
    instance = next(m for m in loaded.model_instances if plant.HasFrameNamed(name, m))
    return plant.GetFrameByName(name, instance)


def _moving_bodies(plant, loaded: LoadedChain) -> list:
    """The model's bodies that move with some chain joint, in body order."""
    joints = [_joint(plant, loaded, name).index() for name in loaded.joint_names]
    affected = set(plant.GetBodiesKinematicallyAffectedBy(joints)) if joints else set()
    return [plant.get_body(i) for i in sorted(affected)]


def _joint(plant, loaded: LoadedChain, name: str):
    instance = next(m for m in loaded.model_instances if plant.HasJointNamed(name, m))
    return plant.GetJointByName(name, instance)


def _model_arm(plant, loaded: LoadedChain, chain: KinematicChain, spec: ModelFileSpec) -> ModelArm:
    lower = np.array(plant.GetPositionLowerLimits(), dtype=float)
    upper = np.array(plant.GetPositionUpperLimits(), dtype=float)
    lower.setflags(write=False)
    upper.setflags(write=False)
    points = chain.link_points(np.zeros(chain.num_positions))[0]
    reach = float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))
    for ax in chain.axes:
        if ax.kind == "prismatic":
            i = chain.position_indices[ax.column]
            reach += float(max(abs(lower[i]), abs(upper[i])))
    # The first joint's origin: the world position of its frame on the parent.
    first = next((ax for ax in chain.axes), None)
    shoulder = np.array(first.p_before if first is not None else points[-1], dtype=float)
    shoulder.setflags(write=False)
    names = position_names(plant)
    return ModelArm(file=loaded.file, joint_names=names, chain_indices=loaded.position_indices,
                    q_lower=lower, q_upper=upper, shoulder_m=shoulder, reach_m=reach,
                    link_radius_m=spec.link_radius_m)


def build_model_from_file(spec: ModelFileSpec, obstacles: Sequence = ()) -> ModelFileArmModel:
    """Build the Drake model of the arm in a model file, with ``obstacles`` welded to the world.

    Args:
        spec: The model file and its chain (base frame, tip frame, tool offset).
        obstacles: ``scene.shapes.ObstacleGeometry`` to weld to the world.

    Raises:
        InputError: A mistake in the file or the spec (naming the file and element).
    """
    return ModelFileArmModel(spec, obstacles)
