"""A Drake user's own diagram as an ``ArmModel``: their robot among their environment's geometry.

:func:`model_from_plant` takes a ``RobotDiagram`` (or any diagram holding a
finalised ``MultibodyPlant`` and its ``SceneGraph``) that the user built, reads
the :class:`~drake_hyperik.arm._arm.Arm` between two of its frames, and wraps
the diagram in the ``ArmModel`` interface every stage takes: ``solve_ik``,
``solve_pose_ik``, ``multistart``, ``solve_path`` and ``build_clutter(model,
...)`` then run inside that diagram.  Every collision geometry that is not on
the arm's own model instance counts as an obstacle (the ``obstacle_geometry_ids``),
so Drake's minimum-distance constraints and the exact verification see the
user's environment as it is.  Such an arm has no ``source``: it cannot be
rebuilt with other obstacles, so the stages use the user's plant itself.
"""

from __future__ import annotations

from pydrake.geometry import Role

from drake_hyperik.arm._arm import arm_from_plant
from drake_hyperik.arm._model_file import LoadedChain
from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.errors import InputError


def model_from_plant(
    diagram,
    base_frame,
    tip_frame,
    *,
    plant=None,
    scene_graph=None,
    name: str = "arm",
    link_radius_m: float = 0.002,
    tool_axis=(0.0, 0.0, 1.0),
) -> ArmModel:
    """The ``ArmModel`` of the chain from ``base_frame`` to ``tip_frame`` in a user's diagram.

    Args:
        diagram: The user's built diagram (a ``RobotDiagram`` gives its plant
            and scene graph; otherwise pass them).
        base_frame: The chain's base ``Frame`` (welded to the world in the plant).
        tip_frame: The chain's tip ``Frame``: targets and poses place its origin.
        plant: The finalised ``MultibodyPlant`` (default ``diagram.plant()``).
        scene_graph: Its ``SceneGraph`` (default ``diagram.scene_graph()``).
        name: A short name for reports.
        link_radius_m: Radius of the paper's cylinder link points along the skeleton.
        tool_axis: The tool's axis in the tip frame (approach constraints).

    Raises:
        InputError: the plant is not finalised, or the tip is not downstream of the base.
    """
    plant = plant if plant is not None else diagram.plant()
    scene_graph = scene_graph if scene_graph is not None else diagram.scene_graph()
    if not plant.is_finalized():
        raise InputError("plant", None, "must be finalised (call plant.Finalize() and build the diagram)")
    model = ArmModel.__new__(ArmModel)
    model.obstacles = ()
    model.diagram, model.plant, model.scene_graph = diagram, plant, scene_graph
    model.context = diagram.CreateDefaultContext()
    model.plant_context = plant.GetMyContextFromRoot(model.context)
    model.tip = model.tip_frame = tip_frame
    try:
        model.arm = arm_from_plant(
            plant, base_frame, tip_frame, name=name, source=None, link_radius_m=link_radius_m, tool_axis=tool_axis
        )
    except ValueError as e:
        raise InputError("tip_frame", tip_frame.name(), str(e)) from None
    model.chain = model.arm.chain
    joints = []
    chain_joints = {j.name for j in model.chain.joints}
    instance = tip_frame.model_instance()
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        if joint.name() in chain_joints:
            joints.append(joint)
    held = [
        plant.get_joint(i).name()
        for i in plant.GetJointIndices(instance)
        if plant.get_joint(i).num_positions() and plant.get_joint(i).name() not in chain_joints
    ]
    model.loaded = LoadedChain(
        file=f"<{name}>",
        model_instances=(instance,),
        base_frame=base_frame.name(),
        tip_frame=tip_frame.name(),
        tip_offset_m=(0.0, 0.0, 0.0),
        joint_names=tuple(j.name() for j in joints),
        joint_types=tuple(j.type_name() for j in joints),
        held_joint_names=tuple(held),
        welded_to_world=None,
        link_collision={},
    ).finalized(plant)
    affected = set(plant.GetBodiesKinematicallyAffectedBy([j.index() for j in joints])) if joints else set()
    model.link_bodies = [plant.get_body(i) for i in sorted(affected)]
    model.joint_names = model.arm.joint_names
    own = {
        gid for i in plant.GetBodyIndices(instance) for gid in plant.GetCollisionGeometriesForBody(plant.get_body(i))
    }
    inspector = scene_graph.model_inspector()
    model.obstacle_geometry_ids = [gid for gid in inspector.GetAllGeometryIds(Role.kProximity) if gid not in own]
    return model
