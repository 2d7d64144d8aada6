"""One arm type for every capability: a serial chain read from a finalised ``MultibodyPlant``.

An :class:`Arm` is what every stage downstream of the model needs to know of an
arm, whichever way its plant was made: the paper's generated arm (its D-H
description written as URDF text and loaded like any user's file), a user's
URDF/SDF, or a Drake user's own plant.  It holds no pydrake object (it pickles
to Dask workers), only what was read from the plant:

- the plant's positions (``joint_names``, Drake's order) with their limits; a
  joint off the chain is *held*: its lower and upper limits equal its default;
- the chain's kinematics (``arm.chain.KinematicChain``): tool-point pose,
  Jacobian and the link skeleton, batched, over the plant's position vector;
- the reach bound about the shoulder (the first chain joint's origin);
- ``source``: how to build the plant again with other obstacles (an
  ``ArmSpec`` or a ``ModelFileSpec``; None for a user's own plant).

The skeleton (:meth:`Arm.joint_centres`) is the polyline from the first chain
joint's origin through every joint origin that does not coincide with the
previous one to the tool point; segment ``k`` is link ``k``.  On the paper's
arm these are exactly the D-H joint centres (base, top of link 1, each universal
joint, tip), so the paper's link points (Table 2) are spread along it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from drake_hyperik.arm._chain import KinematicChain


def wrap_angle(q: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi]."""
    q = np.asarray(q, dtype=float)
    w = np.mod(q + math.pi, 2 * math.pi) - math.pi
    return np.where(w == -math.pi, math.pi, w)


@dataclass(frozen=True, eq=False)
class Arm:
    """A serial chain of a finalised plant, in SI units, over the plant's whole position vector.

    Attributes:
        name: A short name for reports (the model file's stem, or ``hyper9``).
        source: How to build this arm's plant again (``ArmSpec``,
            ``ModelFileSpec``), or None when made from a user's own plant.
        joint_names: One name per plant position, Drake's order (a universal
            joint ``u`` gives ``u_qx`` and ``u_qy``).
        chain: The kinematic chain, base frame to tool point.
        q_lower: Lower position limits (rad or m), -inf where none; a held
            joint's lower and upper limits are its default position.
        q_upper: Upper position limits, likewise.
        q_default: The plant's default positions.
        shoulder_m: World position of the first chain joint's origin.
        reach_m: Upper bound of the tool point's distance from the shoulder.
        link_radius_m: Radius of the capsules given to links without collision
            geometry (and of the paper's cylinder link points).
        base_frame: Name of the chain's base frame.
        tip_frame: Name of the chain's tip frame.
        skeleton_joints: Chain joints that start a skeleton segment.
        tool_axis: Unit axis of the tool in the tool frame (approach
            constraints): the paper's arm its last link (the last D-H frame's
            x axis); any other arm the tip frame's z axis (the ROS convention),
            unless the model's spec names another.
        spec: The ``ArmSpec`` when the arm was generated from one, else None.
    """

    name: str
    source: object
    joint_names: tuple[str, ...]
    chain: KinematicChain
    q_lower: np.ndarray
    q_upper: np.ndarray
    q_default: np.ndarray
    shoulder_m: np.ndarray
    reach_m: float
    link_radius_m: float
    base_frame: str
    tip_frame: str
    skeleton_joints: tuple[int, ...]
    tool_axis: np.ndarray

    @property
    def spec(self):
        """The generating ``ArmSpec`` (the paper's arm family), or None."""
        from drake_hyperik.arm._kinematics import ArmSpec

        return self.source if isinstance(self.source, ArmSpec) else None

    @property
    def num_positions(self) -> int:
        """Number of plant positions (chain and held)."""
        return len(self.joint_names)

    @property
    def chain_indices(self) -> tuple[int, ...]:
        """Plant position indices of the chain's joints (ascending)."""
        return self.chain.position_indices

    @property
    def file(self) -> str | None:
        """The model file the arm was loaded from (None for a generated arm or a user's plant)."""
        path = getattr(self.source, "path", None)
        return None if path is None or self.spec is not None else str(path)

    @property
    def held(self) -> np.ndarray:
        """Mask of the positions held at their defaults (off the chain)."""
        mask = np.ones(self.num_positions, dtype=bool)
        mask[list(self.chain.position_indices)] = False
        return mask

    @property
    def dof(self) -> int:
        """Degrees of freedom of the chain (held positions excluded)."""
        return self.chain.num_positions

    @property
    def has_limits(self) -> bool:
        """Whether any position has a finite limit (held joints count)."""
        return bool(np.any(np.isfinite(self.q_lower)) or np.any(np.isfinite(self.q_upper)))

    @property
    def num_links(self) -> int:
        """Number of skeleton segments (links)."""
        return len(self.skeleton_joints)

    @functools.cached_property
    def link_lengths_m(self) -> tuple[float, ...]:
        """Length of each skeleton segment at the default configuration (m; computed once)."""
        c = self.joint_centres(self.q_default)
        return tuple(float(x) for x in np.linalg.norm(np.diff(c, axis=0), axis=1))

    @property
    def modules(self):
        """The generating ``ArmSpec``'s universal-joint count, or None for other arms."""
        spec = self.spec
        return None if spec is None else spec.modules

    def distance_to_workspace_m(self, p_W: np.ndarray) -> float:
        """How far ``p_W`` lies outside the ball of radius ``reach_m`` about the shoulder."""
        r = float(np.linalg.norm(np.asarray(p_W, dtype=float) - self.shoulder_m))
        return max(0.0, r - self.reach_m)

    # -- kinematics over plant positions, batched over leading dimensions -------------------

    def _chain_q(self, q) -> tuple[np.ndarray, tuple]:
        q = np.asarray(q, dtype=float)
        if q.shape[-1] != self.num_positions:
            raise ValueError(f"expected {self.num_positions} joint positions, got shape {q.shape}")
        lead = q.shape[:-1]
        return self.chain.chain_q(q).reshape(-1, self.chain.num_positions), lead

    def tip_pose(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tool point positions (..., 3) and tip frame rotations (..., 3, 3) in the world."""
        qc, lead = self._chain_q(q)
        p, R = self.chain.tip_pose(qc)
        return p.reshape(lead + (3,)), R.reshape(lead + (3, 3))

    def tip_position(self, q) -> np.ndarray:
        """Tool point position p_WE (m), shape (..., 3)."""
        return self.tip_pose(q)[0]

    def tip_jacobian(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Tool point position and its Jacobian d p_WE / d q over plant positions.

        Returns:
            ``(p, J)`` with shapes ``(..., 3)`` and ``(..., 3, num_positions)``
            (held columns zero).
        """
        qc, lead = self._chain_q(q)
        _, p_tool, axes_w, origins_w, _ = self.chain._walk(qc, record=True)
        J = np.zeros((len(qc), 3, self.num_positions))
        cols = self.chain.position_indices
        for ax, a, o in zip(self.chain.axes, axes_w, origins_w):
            c = cols[ax.column]
            J[:, :, c] += np.cross(a, p_tool - o) if ax.kind == "revolute" else a
        return p_tool.reshape(lead + (3,)), J.reshape(lead + (3, self.num_positions))

    def spatial_jacobian(self, q) -> np.ndarray:
        """Geometric Jacobian (6, num_positions) of the tool point at one ``q`` (rows: v, w)."""
        qc, _ = self._chain_q(q)
        J = np.zeros((6, self.num_positions))
        J[:, list(self.chain.position_indices)] = self.chain.jacobian(qc[0])
        return J

    def joint_centres(self, q) -> np.ndarray:
        """The link skeleton, base to tip, shape ``(..., num_links + 1, 3)`` (m)."""
        qc, lead = self._chain_q(q)
        points = self.chain.link_points(qc)  # (B, n_joints + 1, 3)
        idx = list(self.skeleton_joints) + [points.shape[1] - 1]
        return points[:, idx, :].reshape(lead + (len(idx), 3))

    def clip(self, q) -> np.ndarray:
        """``q`` clipped to the limits."""
        return np.clip(np.asarray(q, dtype=float), self.q_lower, self.q_upper)


def _skeleton(chain: KinematicChain, q0: np.ndarray, rng: np.random.Generator) -> tuple[int, ...]:
    """Chain joints that start a new skeleton point: those not coinciding with the previous one.

    Coincidence is tested at the default and at two random configurations, so
    it is a property of the geometry (two revolute axes through one point), not
    of a pose.
    """
    n = chain.num_positions
    tests = np.vstack([q0, rng.uniform(-math.pi, math.pi, (2, n))])
    points = chain.link_points(tests)  # (3, joints + 1, 3)
    keep = [0]
    for k in range(1, points.shape[1] - 1):
        gap = np.linalg.norm(points[:, k] - points[:, keep[-1]], axis=1)
        if np.max(gap) > 1e-9:
            keep.append(k)
    # A last joint at the tool point adds no segment.
    while len(keep) > 1 and np.max(np.linalg.norm(points[:, -1] - points[:, keep[-1]], axis=1)) <= 1e-9:
        keep.pop()
    return tuple(keep)


def _shoulder_and_reach(chain, q0, skeleton, lower, upper, rng) -> tuple[np.ndarray, float]:
    """The shoulder (the last skeleton point that stays put whatever q) and the reach bound from it.

    The distance between consecutive joint origins is fixed (they sit on one
    body), so the sum of the segments beyond the shoulder bounds the tool
    point's distance from it; a prismatic joint adds its range (infinite
    without limits).
    """
    n = chain.num_positions
    tests = np.vstack([q0, rng.uniform(-math.pi, math.pi, (3, n))])
    points = chain.link_points(tests)
    idx = list(skeleton) + [points.shape[1] - 1]
    pts = points[:, idx, :]
    first = 0
    for k in range(len(idx)):
        if np.max(np.linalg.norm(pts[:, k] - pts[0, k], axis=1)) <= 1e-9:
            first = k
        else:
            break
    seg = np.linalg.norm(np.diff(pts[0, first:], axis=0), axis=1)
    reach = float(np.sum(seg))
    for ax in chain.axes:
        if ax.kind == "prismatic":
            i = chain.position_indices[ax.column]
            reach += float(max(abs(lower[i]), abs(upper[i])))
    shoulder = np.array(pts[0, first], dtype=float)
    shoulder.setflags(write=False)
    return shoulder, reach


def arm_from_plant(
    plant,
    base_frame,
    tip_frame,
    *,
    tip_offset_m=(0.0, 0.0, 0.0),
    name: str = "arm",
    source=None,
    link_radius_m: float = 0.002,
    tool_axis=(0.0, 0.0, 1.0),
) -> Arm:
    """Read the :class:`Arm` between two frames of a finalised ``plant``.

    Args:
        plant: A finalised ``MultibodyPlant`` (joints off the chain are taken
            at their default positions; hold them with equal limits).
        base_frame: The chain's base ``Frame``.
        tip_frame: The chain's tip ``Frame``.
        tip_offset_m: Tool point in ``tip_frame`` coordinates (m).
        name: A short name for reports.
        source: How to rebuild the plant (``ArmSpec`` or ``ModelFileSpec``), or None.
        link_radius_m: Capsule radius for links without collision geometry.
        tool_axis: The tool's axis in the tool frame (normalised here).
    """
    chain = KinematicChain(plant, base_frame, tip_frame, tip_offset_m)
    lower = np.array(plant.GetPositionLowerLimits(), dtype=float)
    upper = np.array(plant.GetPositionUpperLimits(), dtype=float)
    default = np.array(plant.GetDefaultPositions(), dtype=float)
    for a in (lower, upper, default):
        a.setflags(write=False)
    q0 = chain.chain_q(default)
    rng = np.random.default_rng(0)
    skeleton = _skeleton(chain, q0, rng)
    shoulder, reach = _shoulder_and_reach(chain, q0, skeleton, lower, upper, rng)
    names = tuple(plant.GetPositionNames(add_model_instance_prefix=False, always_add_suffix=False))
    return Arm(
        name=name,
        source=source,
        joint_names=names,
        chain=chain,
        q_lower=lower,
        q_upper=upper,
        q_default=default,
        shoulder_m=shoulder,
        reach_m=reach,
        link_radius_m=float(link_radius_m),
        base_frame=base_frame.name(),
        tip_frame=tip_frame.name(),
        skeleton_joints=skeleton,
        tool_axis=np.asarray(tool_axis, dtype=float) / np.linalg.norm(tool_axis),
    )
