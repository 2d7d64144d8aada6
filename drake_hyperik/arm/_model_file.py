"""Bring your own arm: a serial chain read from a URDF or SDF model file.

:func:`load_model_file` adds the model to a ``RobotDiagramBuilder``'s plant,
welds the chain's base to the world and describes the chain from
``base_frame`` to ``tip_frame`` as a :class:`LoadedChain`.  Joints on that
chain may be revolute, continuous (a revolute joint without limits),
prismatic, Drake universal (``<drake:joint type="universal">``) or fixed; a
universal joint written as two revolute joints with a massless link between
is simply two revolute joints.  Every other joint of the model is held at its
default position.

Welding: when the base body has no parent joint, ``base_frame`` itself is
welded to the world origin.  When the model already attaches its root to the
world (a URDF joint to link ``world``), nothing is welded.  When the base is
further down the tree, the model's free root body is welded to the world and
the joints above the base are held.

Mistakes in the file or the spec raise :class:`~drake_hyperik.errors.InputError`
naming the file and the element: :mod:`~drake_hyperik.arm._model_xml` reads and
checks the XML before Drake sees it (where Drake would crash or throw a bare
``ValueError``), and this module refuses a chain without a movable joint.
Drake's parser warnings are said once, as ``warnings.warn`` lines naming the
file, one per kind (``hyperik`` prints them on stderr); so is a link whose
collision mesh could not be converted and that gets capsules instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from pydrake.geometry import Capsule, Sphere
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import CoulombFriction

import drake_hyperik.arm._meshes as meshes
import drake_hyperik.arm._model_xml as model_xml
from drake_hyperik.arm._model_parse import parse_model, register_packages, warn_once
from drake_hyperik.errors import InputError

SUPPORTED_CHAIN_JOINTS = ("revolute", "prismatic", "universal", "weld")
CAPSULES = "capsules"
NONE = "none"
WORLD = "world"


@dataclass(frozen=True)
class ModelFileSpec:
    """Where a user's arm is and which part of it is the chain.

    Attributes:
        path: The ``.urdf`` or ``.sdf`` file.
        tip_frame: Frame (or link) at the end of the chain.
        package_paths: Package name -> folder, for ``package://`` URIs.
        base_frame: Frame at the start of the chain, welded to the world;
            None means the model's root body.
        tip_offset_m: Tool point in ``tip_frame`` coordinates, metres.
        link_radius_m: Radius of the capsules given to links with no usable
            collision geometry, metres.
        mesh_cache_dir: Folder for meshes converted to OBJ; None means
            ``~/.cache/drake_hyperik/meshes``.
        tool_axis: The tool's axis in the tool frame (approach constraints
            and capability maps); None means the tip frame's z axis.
    """

    path: Path
    tip_frame: str
    package_paths: dict[str, str] = field(default_factory=dict)
    base_frame: str | None = None
    tip_offset_m: tuple[float, float, float] = (0.0, 0.0, 0.0)
    link_radius_m: float = 0.002
    mesh_cache_dir: Path | None = None
    tool_axis: tuple[float, float, float] | None = None

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))
        if self.tool_axis is not None:
            axis = tuple(float(x) for x in self.tool_axis)
            if len(axis) != 3 or not all(math.isfinite(x) for x in axis) or not any(axis):
                raise InputError("tool_axis", self.tool_axis, "must be a non-zero [x, y, z]", file=str(self.path))
            object.__setattr__(self, "tool_axis", axis)
        offset = tuple(float(x) for x in self.tip_offset_m)
        if len(offset) != 3 or not all(math.isfinite(x) for x in offset):
            raise InputError("tip_offset_m", self.tip_offset_m, "must be three finite numbers", file=str(self.path))
        object.__setattr__(self, "tip_offset_m", offset)
        if not self.link_radius_m > 0:
            raise InputError("link_radius_m", self.link_radius_m, "must be positive", file=str(self.path))


@dataclass(frozen=True)
class LoadedChain:
    """The serial chain of a loaded model file.

    Attributes:
        file: The model file.
        model_instances: Drake model instances the file added.
        base_frame: Name of the chain's base frame (``"world"`` possible).
        tip_frame: Name of the chain's tip frame.
        tip_offset_m: Tool point in the tip frame, metres.
        joint_names: Chain joints (fixed ones excluded), in the plant's
            position order once finalised (base to tip before).
        joint_types: Drake type name of each chain joint.
        held_joint_names: The model's other movable joints, held at their
            default positions.
        welded_to_world: Name of the frame this loader welded, or None.
        link_collision: Per link: ``"model"``, ``"converted meshes"``,
            ``"capsules"`` or ``"none"``.
        notes: Why collision elements were dropped, one line each.
        position_indices: Indices in the plant's q of the chain's positions
            (universal: two), ascending; None before ``Finalize``.
        lower_limits: Position lower limits per chain position (-inf where
            the model gives none); None before ``Finalize``.
        upper_limits: Position upper limits, likewise.
    """

    file: str
    model_instances: tuple
    base_frame: str
    tip_frame: str
    tip_offset_m: tuple[float, float, float]
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    held_joint_names: tuple[str, ...]
    welded_to_world: str | None
    link_collision: dict[str, str]
    notes: tuple[str, ...] = ()
    position_indices: tuple[int, ...] | None = None
    lower_limits: np.ndarray | None = None
    upper_limits: np.ndarray | None = None

    @property
    def collision_mode(self) -> str:
        """``"capsules"`` if any link has capsules, else ``"converted meshes"``
        if any mesh was converted, else ``"model"``."""
        modes = set(self.link_collision.values())
        for mode in (CAPSULES, meshes.CONVERTED):
            if mode in modes:
                return mode
        return meshes.MODEL

    @property
    def num_positions(self) -> int:
        """Number of chain positions (needs a finalised plant)."""
        return len(self.position_indices or ())

    def finalized(self, plant) -> "LoadedChain":
        """This description with position indices and limits, from ``plant``
        after ``plant.Finalize()``."""
        joints = [_joint_named(plant, name, self.model_instances) for name in self.joint_names]
        joints.sort(key=lambda j: j.position_start())
        indices = [j.position_start() + k for j in joints for k in range(j.num_positions())]
        lower = np.concatenate([j.position_lower_limits() for j in joints] or [np.zeros(0)])
        upper = np.concatenate([j.position_upper_limits() for j in joints] or [np.zeros(0)])
        return replace(
            self,
            joint_names=tuple(j.name() for j in joints),
            joint_types=tuple(j.type_name() for j in joints),
            position_indices=tuple(indices),
            lower_limits=lower,
            upper_limits=upper,
        )


def _joint_named(plant, name, instances):
    for instance in instances:
        if plant.HasJointNamed(name, instance):
            return plant.GetJointByName(name, instance)
    raise KeyError(name)


def load_model_file(spec: ModelFileSpec, builder, *, finalize: bool = True) -> LoadedChain:
    """Add the model file to a ``RobotDiagramBuilder`` and describe its chain.

    Args:
        spec: The file and the chain's frames.
        builder: A ``pydrake.planning.RobotDiagramBuilder``.
        finalize: Finalise the plant and fill in position indices and limits;
            with False, call ``loaded.finalized(plant)`` after adding more.

    Raises:
        InputError: A mistake in the file or the spec.
    """
    loaded = add_model_file(spec, builder.plant(), builder.parser())
    if finalize:
        builder.plant().Finalize()
        loaded = loaded.finalized(builder.plant())
    return loaded


def add_model_file(spec: ModelFileSpec, plant, parser) -> LoadedChain:
    """Parse, check and weld the model into an unfinalised ``plant``.

    Args:
        spec: The file and the chain's frames.
        plant: The ``MultibodyPlant`` ``parser`` adds to (not finalised).
        parser: A ``pydrake.multibody.parsing.Parser`` of ``plant``.

    Raises:
        InputError: A mistake in the file or the spec.
    """
    file = str(spec.path)
    root, namespaces = model_xml.read_model_xml(spec.path)
    model_xml.check_model_xml(root, file)
    register_packages(parser, spec.package_paths, file)
    model = meshes.rewrite_model(
        root, namespaces, path=spec.path, package_paths=spec.package_paths, cache_dir=spec.mesh_cache_dir
    )
    instances = parse_model(parser, model, file)
    tree = _Tree(plant, instances, file)
    base, tip = tree.base_frame(spec.base_frame), tree.frame("tip_frame", spec.tip_frame)
    chain = tree.chain(base, tip, base_field="base_frame" if spec.base_frame else "tip_frame")
    welded = tree.weld_root(base)
    link_collision = _add_capsules(plant, tree, model.link_collision, spec.link_radius_m)
    say_dropped_meshes(model.dropped_collision, link_collision, spec.link_radius_m, file)
    movable = [j for j in chain if j.type_name() != "weld"]
    held = [j.name() for j in tree.joints if j.type_name() != "weld" and j not in movable]
    return LoadedChain(
        file=file,
        model_instances=instances,
        base_frame=base.name(),
        tip_frame=tip.name(),
        tip_offset_m=spec.tip_offset_m,
        joint_names=tuple(j.name() for j in movable),
        joint_types=tuple(j.type_name() for j in movable),
        held_joint_names=tuple(held),
        welded_to_world=welded,
        link_collision=link_collision,
        notes=tuple(model.notes),
    )


def say_dropped_meshes(dropped: dict[str, str], link_collision: dict[str, str], radius: float, file: str):
    """One console line per link whose collision meshes could not be converted."""
    for link, why in dropped.items():
        instead = (
            f"capsules of radius {radius * 1e3:g} mm stand in for it"
            if link_collision.get(link) == CAPSULES
            else "it has no collision geometry"
        )
        warn_once(f"{file}: link '{link}': collision mesh {why}; {instead}")


class _Tree:
    """The joints and frames of the freshly parsed model, before Finalize."""

    def __init__(self, plant, instances, file):
        self.plant, self.instances, self.file = plant, instances, file
        self.joints = [plant.get_joint(i) for m in instances for i in plant.GetJointIndices(m)]
        self.parent_joint = {}
        for joint in self.joints:
            child = joint.child_body().index()
            if child in self.parent_joint:
                other = self.parent_joint[child].name()
                raise InputError(
                    "joint",
                    joint.name(),
                    f"closes a kinematic loop: link "
                    f"'{joint.child_body().name()}' is already the child of joint "
                    f"'{other}'; only trees are supported",
                    file=file,
                )
            self.parent_joint[child] = joint

    def frame(self, field_name, name):
        """The model's frame called ``name``, or InputError."""
        if name == WORLD:
            return self.plant.world_frame()
        for instance in self.instances:
            if self.plant.HasFrameNamed(name, instance):
                return self.plant.GetFrameByName(name, instance)
        names = sorted(
            {self.plant.get_frame(i).name() for m in self.instances for i in self.plant.GetFrameIndices(m)} - {""}
        )
        shown = ", ".join(names[:40]) + (", ..." if len(names) > 40 else "")
        raise InputError(field_name, name, f"is not a frame of the model; frames: {shown}", file=self.file)

    def path_to_root(self, body):
        """Joints from ``body`` up to the root, tip first; raises on cycles."""
        joints, seen = [], {body.index()}
        while body.index() in self.parent_joint:
            joint = self.parent_joint[body.index()]
            joints.append(joint)
            body = joint.parent_body()
            if body.index() in seen:
                raise InputError("joint", joint.name(), "closes a kinematic loop", file=self.file)
            seen.add(body.index())
        return joints, body

    def base_frame(self, name):
        """The chain's base: the named frame, or the root body of the model."""
        if name is not None:
            return self.frame("base_frame", name)
        roots = {
            self.path_to_root(self.plant.get_body(i))[1].index()
            for m in self.instances
            for i in self.plant.GetBodyIndices(m)
        }
        world = self.plant.world_body().index()
        attached = [j for j in self.joints if j.parent_body().index() == world]
        if len(attached) == 1 and attached[0].type_name() == "weld":
            return attached[0].child_body().body_frame()
        if world in roots:
            return self.plant.world_frame()
        if len(roots) != 1:
            raise InputError("base_frame", None, "must be given: the model has several root links", file=self.file)
        return self.plant.get_body(roots.pop()).body_frame()

    def chain(self, base, tip, base_field="base_frame"):
        """Joints from ``base`` to ``tip`` (base first), checked: supported types,
        one movable joint at least (else InputError on ``base_field``)."""
        up, _ = self.path_to_root(tip.body())
        base_body = base.body().index()
        stop = next((k for k, j in enumerate(up) if j.parent_body().index() == base_body), None)
        if tip.body().index() == base_body:
            stop = -1
        if stop is None:
            route = " <- ".join([tip.body().name()] + [j.parent_body().name() for j in up])
            raise InputError(
                "tip_frame",
                tip.name(),
                f"is not downstream of base frame "
                f"'{base.name()}' (link '{base.body().name()}'): its path to the "
                f"root is {route}; base and tip must lie on one serial chain",
                file=self.file,
            )
        chain = list(reversed(up[: stop + 1]))
        for joint in chain:
            if joint.type_name() not in SUPPORTED_CHAIN_JOINTS:
                raise InputError(
                    "joint",
                    joint.name(),
                    f"has type '{joint.type_name()}', which "
                    "is not supported on the chain from "
                    f"'{base.name()}' to '{tip.name()}'; supported: revolute, "
                    "continuous, prismatic, universal, fixed",
                    file=self.file,
                )
        if all(joint.type_name() == "weld" for joint in chain):
            name = base.name() if base_field == "base_frame" else tip.name()
            raise InputError(
                base_field,
                name,
                f"leaves nothing to solve: the chain from '{base.name()}' to '{tip.name()}' has no movable joints",
                file=self.file,
            )
        return chain

    def weld_root(self, base):
        """Weld the base (or the free root above it) to the world; its name or None."""
        plant = self.plant
        _, root = self.path_to_root(base.body())
        if root.index() == plant.world_body().index():
            return None
        frame = base if root.index() == base.body().index() else root.body_frame()
        plant.WeldFrames(plant.world_frame(), frame, RigidTransform())
        return frame.name()


def _add_capsules(plant, tree, link_collision, radius):
    """Capsules on links with no usable collision geometry; per-link modes."""
    modes = {}
    can_register = plant.geometry_source_is_registered()
    children = {}
    for joint in tree.joints:
        children.setdefault(joint.parent_body().index(), []).append(joint)
    bodies = [plant.get_body(i) for m in tree.instances for i in plant.GetBodyIndices(m)]
    for body in bodies:
        mode = link_collision.get(body.name())
        if mode in (meshes.MODEL, meshes.CONVERTED):
            modes[body.name()] = mode
            continue
        segments = [j.frame_on_parent().GetFixedPoseInBodyFrame().translation() for j in children.get(body.index(), [])]
        segments = [p for p in segments if np.linalg.norm(p) > 1e-9]
        if not can_register or (not segments and mode is None):
            modes[body.name()] = NONE
            continue
        for k, p in enumerate(segments):
            _register_capsule(plant, body, p, radius, f"capsule{k}")
        if not segments:  # dropped meshes on a leaf link: a ball at its origin
            plant.RegisterCollisionGeometry(
                body, RigidTransform(), Sphere(radius), f"{body.name()}_ball", CoulombFriction(0.9, 0.8)
            )
        modes[body.name()] = CAPSULES
    return modes


def _register_capsule(plant, body, p, radius, suffix):
    """A capsule from the body origin to ``p`` (body frame)."""
    length = float(np.linalg.norm(p))
    z = np.asarray(p, float) / length
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    rotation = RotationMatrix(np.column_stack([x, np.cross(z, x), z]))
    pose = RigidTransform(rotation, 0.5 * np.asarray(p, float))
    plant.RegisterCollisionGeometry(
        body, pose, Capsule(radius, length), f"{body.name()}_{suffix}", CoulombFriction(0.9, 0.8)
    )
