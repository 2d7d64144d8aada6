"""The arm as a Drake ``MultibodyPlant`` (and ``SceneGraph``), with obstacles welded to the world.

``build_model`` parses the arm's URDF (generated or the user's) into a ``RobotDiagram``; obstacle
geometry (``scene._shapes.ObstacleGeometry``: a name, a pydrake ``Shape`` and its pose in the
world) is registered on the world body before the plant is finalised, so
``InverseKinematics`` distance constraints and the exact SceneGraph distance
queries of verification see the same scene.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import cast

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.planning import RobotDiagram, RobotDiagramBuilder

from drake_hyperik.arm._arm import Arm, arm_from_plant
from drake_hyperik.arm._urdf import CHAIN_TIP_FRAME, arm_urdf, urdf_filename


class ArmModel:
    """A finalised plant of an arm, its scene, and a context to evaluate it.

    Every arm is built the same way (:func:`build_model`): the paper's arm
    family (an ``ArmSpec``) is written as URDF text to a cached file and loaded
    like a user's model file (``ModelFileSpec``): base weld, tip frame and tool
    offset, held joints, limits, obstacles welded to the world, finalise.

    Attributes:
        arm: The :class:`~drake_hyperik.arm._arm.Arm` read from the plant.
        diagram: The ``RobotDiagram`` (plant + scene graph).
        plant: The ``MultibodyPlant``; positions in ``arm.joint_names`` order.
        scene_graph: The ``SceneGraph``.
        tip: The tool frame (``hyperik_tip``, on the tip frame).
        tip_frame: The chain's tip frame.
        chain: ``arm.chain``.
        loaded: The loader's :class:`~drake_hyperik.arm._model_file.LoadedChain`
            (None for a user's own plant).
        joint_names: ``arm.joint_names``.
        context: A diagram context owned by this model.
        plant_context: The plant's sub-context of ``context``.
        obstacles: The obstacle geometry registered in the scene.
        obstacle_geometry_ids: Collision geometry ids of the obstacles.
        link_bodies: The bodies that move with some chain joint, in body order.
    """

    def __init__(self, source, obstacles: Sequence = ()):
        from drake_hyperik.arm._kinematics import ArmSpec
        from drake_hyperik.arm._model_file import add_model_file

        self.obstacles = tuple(obstacles)
        spec = source
        if isinstance(source, ArmSpec):
            spec = generated_model_spec(source)
        builder = RobotDiagramBuilder(time_step=0.0)
        plant = builder.plant()
        loaded = add_model_file(spec, plant, builder.parser())
        tip = _frame(plant, loaded, loaded.tip_frame)
        self.tip = plant.AddFrame(FixedOffsetFrame(TIP_FRAME, tip, RigidTransform(loaded.tip_offset_m)))  # type: ignore[call-overload]  # pydrake stub: p takes any 3-sequence
        for name in loaded.held_joint_names:
            joint = _joint(plant, loaded, name)
            default = joint.default_positions()
            joint.set_position_limits(default, default)
        if isinstance(source, ArmSpec) and source.has_limits:
            _set_spec_limits(plant, loaded, source)
        self.obstacle_geometry_ids = register_obstacles(plant, self.obstacles)
        plant.Finalize()
        self.loaded = loaded.finalized(plant)
        self.diagram = cast(RobotDiagram, builder.Build())  # pydrake's stub says object
        self.plant = plant
        self.scene_graph = self.diagram.scene_graph()
        self.tip_frame = tip
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyContextFromRoot(self.context)
        base = _frame(plant, self.loaded, self.loaded.base_frame)
        name = f"hyper{source.num_positions}" if isinstance(source, ArmSpec) else Path(str(spec.path)).stem
        tool_axis = (1.0, 0.0, 0.0) if isinstance(source, ArmSpec) else (spec.tool_axis or (0.0, 0.0, 1.0))
        self.arm = arm_from_plant(
            plant,
            base,
            tip,
            tip_offset_m=self.loaded.tip_offset_m,
            name=name,
            source=source,
            link_radius_m=spec.link_radius_m,
            tool_axis=tool_axis,
        )
        self.chain = self.arm.chain
        self.link_bodies = _moving_bodies(plant, self.loaded)
        self.joint_names = self.arm.joint_names

    @property
    def num_positions(self) -> int:
        return self.plant.num_positions()

    def tip_position(self, q: np.ndarray) -> np.ndarray:
        """End-effector position p_WE (m) by Drake forward kinematics."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        return self.tip.CalcPoseInWorld(self.plant_context).translation().copy()

    def tip_transform(self, q: np.ndarray) -> RigidTransform:
        """The tool frame's pose X_WE by Drake forward kinematics."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        return self.tip.CalcPoseInWorld(self.plant_context)

    def position_error_m(self, q: np.ndarray, p_W_target: np.ndarray) -> float:
        """Distance from the end-effector at ``q`` to the target (m), by Drake FK."""
        return float(np.linalg.norm(self.tip_position(q) - np.asarray(p_W_target, dtype=float)))

    def link_poses(self, q: np.ndarray) -> list[RigidTransform]:
        """World poses of the link bodies at ``q``."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        return [self.plant.EvalBodyPoseInWorld(self.plant_context, b) for b in self.link_bodies]

    def query_object(self, q: np.ndarray):
        """The SceneGraph query object at ``q`` (for exact distance queries)."""
        self.plant.SetPositions(self.plant_context, np.asarray(q, dtype=float))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        return self.plant.get_geometry_query_input_port().Eval(self.plant_context)


TIP_FRAME = "hyperik_tip"


def generated_model_spec(arm):
    """The ``ModelFileSpec`` of an ``ArmSpec``: its URDF text written once to a cache file.

    The file is named by the text's hash, under ``$XDG_CACHE_HOME/drake_hyperik/arms``
    (or the temporary folder when that cannot be written), so building the
    same arm again reads the same file.
    """
    from drake_hyperik.arm._model_file import ModelFileSpec

    text = arm_urdf(arm)
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    name = f"{Path(urdf_filename(arm)).stem}-{digest}.urdf"
    for folder in _cache_dirs():
        path = folder / name
        try:
            if not path.is_file() or path.read_text() != text:
                folder.mkdir(parents=True, exist_ok=True)
                tmp = folder / f".{name}.{os.getpid()}.tmp"
                tmp.write_text(text)
                os.replace(tmp, path)
            break
        except OSError:
            continue
    else:  # pragma: no cover - no writable folder at all
        raise OSError("no writable folder for the generated arm's URDF")
    return ModelFileSpec(path=path, tip_frame=CHAIN_TIP_FRAME, link_radius_m=arm.link_radius_m)


def _cache_dirs() -> list[Path]:
    home = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return [Path(home) / "drake_hyperik" / "arms", Path(tempfile.gettempdir()) / "drake_hyperik_arms"]


def _set_spec_limits(plant, loaded, arm) -> None:
    """The ``ArmSpec``'s joint limits on the generated joints (URDF order is Drake's order)."""
    lo, hi = arm.q_lower, arm.q_upper
    start = 0
    for name in loaded.joint_names:
        joint = _joint(plant, loaded, name)
        k = joint.num_positions()
        joint.set_position_limits(lo[start : start + k], hi[start : start + k])
        start += k


def _frame(plant, loaded, name: str):
    if name == "world":
        return plant.world_frame()
    instance = next(m for m in loaded.model_instances if plant.HasFrameNamed(name, m))
    return plant.GetFrameByName(name, instance)


def _joint(plant, loaded, name: str):
    instance = next(m for m in loaded.model_instances if plant.HasJointNamed(name, m))
    return plant.GetJointByName(name, instance)


def _moving_bodies(plant, loaded) -> list:
    """The model's bodies that move with some chain joint, in body order."""
    joints = [_joint(plant, loaded, name).index() for name in loaded.joint_names]
    affected = set(plant.GetBodiesKinematicallyAffectedBy(joints)) if joints else set()
    return [plant.get_body(i) for i in sorted(affected)]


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


def build_model(arm, obstacles: Sequence = ()) -> ArmModel:
    """Build the Drake model of an arm with ``obstacles`` welded to the world.

    Args:
        arm: An :class:`~drake_hyperik.arm._arm.Arm` (its ``source`` is rebuilt),
            an ``ArmSpec`` (the paper's arm family) or a ``ModelFileSpec`` (a
            user's URDF/SDF).
        obstacles: ``scene._shapes.ObstacleGeometry`` to weld to the world.

    Raises:
        InputError: A mistake in the model file or the spec.
    """
    if isinstance(arm, Arm):
        if arm.source is None:
            raise ValueError(f"arm '{arm.name}' was read from a user's plant and cannot be rebuilt")
        arm = arm.source
    model = ArmModel(arm, obstacles)
    _ARMS.setdefault(repr(arm), model.arm)  # obstacles add no body: the same Arm, read once
    return model


_ARMS: dict = {}


def load_arm(source):
    """The :class:`~drake_hyperik.arm._arm.Arm` of an ``ArmSpec`` or ``ModelFileSpec`` (built once, cached).

    A ``build_model`` of the same source fills the cache too, so a runner that
    builds its model first reads the arm from it instead of building another plant.
    """
    key = repr(source)
    arm = _ARMS.get(key)
    if arm is None:
        arm = _ARMS[key] = ArmModel(source).arm
    return arm


def exclude_collisions_within(model, geometry_ids) -> None:
    """Exclude every pair among ``geometry_ids`` from the collision queries of ``model.context``.

    ``model`` is any model with ``scene_graph`` and a root ``context``.
    """
    sg_context = model.scene_graph.GetMyMutableContextFromRoot(model.context)
    manager = model.scene_graph.collision_filter_manager(sg_context)
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(list(geometry_ids))))


def as_arm(arm):
    """The :class:`~drake_hyperik.arm._arm.Arm` of ``arm``: itself, or that of an ``ArmSpec`` / ``ModelFileSpec``."""
    return arm if isinstance(arm, Arm) else load_arm(arm)
