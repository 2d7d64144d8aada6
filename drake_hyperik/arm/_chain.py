"""A serial chain read out of a finalised plant, with batched numpy kinematics.

:class:`KinematicChain` walks the plant from the tip frame up to the base
frame and stores, per chain joint, its kind and axis and the fixed transforms
in between (welds and joint frames folded in).  Joints off the chain are taken
at their default positions, so ``tip_pose`` equals Drake's forward kinematics
for any chain q with the other positions at their defaults.

A universal joint is stored as two revolute axes (Drake: ``R_FM = Rx(q0)
Ry(q1)``): about F's x, then about the turned y, with no offset between.

The chain's q columns are its plant positions in ascending plant order
(``position_indices``); :meth:`KinematicChain.chain_q` selects them from a
full plant q.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_X, _Y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class ChainAxis:
    """One degree of freedom of the chain.

    Attributes:
        kind: ``"revolute"`` or ``"prismatic"``.
        axis: Unit axis in the frame the axis turns/slides in.
        column: Its column in the chain's q.
        R_before: Rotation from the previous axis' frame (or the world) to
            this axis' frame.
        p_before: Translation of that fixed transform, metres.
        joint: Index into :attr:`KinematicChain.joints`.
    """

    kind: str
    axis: np.ndarray
    column: int
    R_before: np.ndarray
    p_before: np.ndarray
    joint: int


@dataclass(frozen=True)
class ChainJoint:
    """A chain joint: its plant name, Drake type and q columns."""

    name: str
    type_name: str
    columns: tuple[int, ...]


def _rotations(axis: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Rotation matrices (B,3,3) about one unit ``axis`` by ``angles`` (B,)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    s, c = np.sin(angles)[:, None, None], np.cos(angles)[:, None, None]
    return np.eye(3) + s * k + (1.0 - c) * (k @ k)


class KinematicChain:
    """Serial chain between two frames of a finalised ``MultibodyPlant``.

    Attributes:
        joints: The movable chain joints, base to tip.
        axes: The chain's degrees of freedom, base to tip.
        position_indices: Plant position index of each q column (ascending).
        R_tip, p_tip: Fixed transform from the last axis frame to the tool
            point (tip frame turned, offset included).
        num_positions: Number of q columns.
    """

    def __init__(self, plant, base_frame, tip_frame, tip_offset_m=(0.0, 0.0, 0.0), context=None):
        """Read the chain from ``plant`` between two frames.

        Args:
            plant: A finalised ``MultibodyPlant``.
            base_frame: The chain's base ``Frame`` (upstream of ``tip_frame``).
            tip_frame: The chain's tip ``Frame``.
            tip_offset_m: Tool point in ``tip_frame`` coordinates, metres.
            context: Plant context giving the off-chain joints' positions;
                the plant's default context if None.

        Raises:
            ValueError: The tip is not downstream of the base, or a joint on
                the chain is neither revolute, prismatic, universal nor weld.
        """
        context = plant.CreateDefaultContext() if context is None else context
        joints = _chain_joints(plant, base_frame, tip_frame)
        starts = sorted(j.position_start() + k for j in joints for k in range(j.num_positions()))
        column = {index: c for c, index in enumerate(starts)}
        self.position_indices = tuple(starts)
        self.num_positions = len(starts)
        self.joints, axes = [], []
        previous = plant.world_frame()
        for j in joints:
            X = plant.CalcRelativeTransform(context, previous, j.frame_on_parent())
            R, p = X.rotation().matrix(), X.translation()
            columns = tuple(column[j.position_start() + k] for k in range(j.num_positions()))
            for kind, axis, c in _joint_axes(j, columns):
                axes.append(ChainAxis(kind, axis, c, R, p, len(self.joints)))
                R, p = np.eye(3), np.zeros(3)
            self.joints.append(ChainJoint(j.name(), j.type_name(), columns))
            previous = j.frame_on_child()
        X = plant.CalcRelativeTransform(context, previous, tip_frame)
        self.R_tip = X.rotation().matrix()
        self.p_tip = X.translation() + self.R_tip @ np.asarray(tip_offset_m, float)
        self.axes = tuple(axes)
        self.joints = tuple(self.joints)

    @classmethod
    def from_loaded(cls, plant, loaded, context=None) -> "KinematicChain":
        """The chain a :class:`~drake_hyperik.arm._model_file.LoadedChain` describes."""
        frames = []
        for name in (loaded.base_frame, loaded.tip_frame):
            if name == "world":
                frames.append(plant.world_frame())
                continue
            instance = next(m for m in loaded.model_instances if plant.HasFrameNamed(name, m))
            frames.append(plant.GetFrameByName(name, instance))
        return cls(plant, frames[0], frames[1], loaded.tip_offset_m, context)

    def chain_q(self, q_plant: np.ndarray) -> np.ndarray:
        """The chain's columns of plant positions (..., nq) -> (..., n)."""
        return np.asarray(q_plant, float)[..., list(self.position_indices)]

    def _batch(self, q_batch) -> np.ndarray:
        q = np.asarray(q_batch, float)
        q = q[None, :] if q.ndim == 1 else q
        if q.ndim != 2 or q.shape[1] != self.num_positions:
            raise ValueError(f"q_batch must have shape (B, {self.num_positions}), got {np.shape(q_batch)}")
        return q

    def _walk(self, q: np.ndarray, record: bool = False):
        """World rotation (B,3,3) and position (B,3) of the tool point.

        With ``record``, also per axis the world axis (B,3) and origin (B,3),
        and per joint the world origin of its child frame (B,3).
        """
        batch = q.shape[0]
        R = np.broadcast_to(np.eye(3), (batch, 3, 3)).copy()
        p = np.zeros((batch, 3))
        axes_w, origins_w, joint_w = [], [], [None] * len(self.joints)
        for ax in self.axes:
            p = p + R @ ax.p_before
            R = R @ ax.R_before
            if record:
                axes_w.append(R @ ax.axis)
                origins_w.append(p)
            theta = q[:, ax.column]
            if ax.kind == "revolute":
                R = R @ _rotations(ax.axis, theta)
            else:
                p = p + (R @ ax.axis) * theta[:, None]
            joint_w[ax.joint] = p
        p_tool = p + R @ self.p_tip
        R_tool = R @ self.R_tip
        return R_tool, p_tool, axes_w, origins_w, joint_w

    def tip_pose(self, q_batch) -> tuple[np.ndarray, np.ndarray]:
        """Tool point positions (B,3) and tip frame rotations (B,3,3) in the world.

        Args:
            q_batch: Chain positions (B, n) or (n,), radians / metres.
        """
        R, p, *_ = self._walk(self._batch(q_batch))
        return p, R

    def tip_position(self, q_batch) -> np.ndarray:
        """Tool point positions (B,3) in the world, metres."""
        return self.tip_pose(q_batch)[0]

    def jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian (6, n) of the tool point, world frame.

        Rows 0-2: translational velocity of the tool point; rows 3-5: angular
        velocity of the tip frame; column k: d/dq_k.
        """
        q = self._batch(q)
        if q.shape[0] != 1:
            raise ValueError("jacobian takes one configuration")
        _, p_tool, axes_w, origins_w, _ = self._walk(q, record=True)
        J = np.zeros((6, self.num_positions))
        for ax, a, o in zip(self.axes, axes_w, origins_w):
            a = a[0]
            if ax.kind == "revolute":
                J[:3, ax.column] += np.cross(a, p_tool[0] - o[0])
                J[3:, ax.column] += a
            else:
                J[:3, ax.column] += a
        return J

    def link_points(self, q_batch, samples_per_link: int = 0) -> np.ndarray:
        """World positions of every chain joint origin and the tool point.

        Args:
            q_batch: Chain positions (B, n) or (n,).
            samples_per_link: Extra evenly spaced points between consecutive
                points (0 gives just the joints and the tool point).

        Returns:
            (B, m, 3) with m = (n_joints) * (samples_per_link + 1) + 1, base
            to tip; a joint's origin is that of its child frame (it moves with
            a prismatic joint).
        """
        _, p_tool, _, _, joint_w = self._walk(self._batch(q_batch), record=True)
        points = np.stack(joint_w + [p_tool], axis=1)
        if samples_per_link <= 0 or points.shape[1] < 2:
            return points
        t = np.arange(samples_per_link + 1) / (samples_per_link + 1)
        starts, ends = points[:, :-1, None, :], points[:, 1:, None, :]
        inner = starts + (ends - starts) * t[None, None, :, None]
        inner = inner.reshape(points.shape[0], -1, 3)
        return np.concatenate([inner, points[:, -1:, :]], axis=1)


def _joint_axes(joint, columns):
    """(kind, axis, column) per degree of freedom of a chain joint."""
    kind = joint.type_name()
    if kind == "revolute":
        return [("revolute", np.asarray(joint.revolute_axis(), float), columns[0])]
    if kind == "prismatic":
        return [("prismatic", np.asarray(joint.translation_axis(), float), columns[0])]
    if kind == "universal":
        return [("revolute", _X, columns[0]), ("revolute", _Y, columns[1])]
    raise ValueError(
        f"joint '{joint.name()}' has type '{kind}', which a KinematicChain "
        "does not support (revolute, prismatic, universal, weld)"
    )


def _chain_joints(plant, base_frame, tip_frame):
    """Movable joints from base to tip frame (base first)."""
    inboard = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        inboard[joint.child_body().index()] = joint
    body, base_body, joints = tip_frame.body(), base_frame.body().index(), []
    while body.index() != base_body:
        if body.index() not in inboard:
            raise ValueError(f"tip frame '{tip_frame.name()}' is not downstream of base frame '{base_frame.name()}'")
        joint = inboard[body.index()]
        joints.append(joint)
        body = joint.parent_body()
    joints.reverse()
    movable = [j for j in joints if j.type_name() != "weld"]
    for j in movable:
        _joint_axes(j, (0, 0))  # raises on unsupported types
    return movable
