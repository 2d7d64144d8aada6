"""The paper's collision detection (Sect. 2.2, Table 2, Sect. 3.3), vectorised with numpy.

A link is the segment between two consecutive ``arm.joint_centres``.  The
paper discretises it into points, as many as its length in mm (20 points on a
20 mm link), or, for cylindrical links (Sect. 3.3, Fig. 15), puts a circle of
surface points of the link's radius around each of those axis points.  A
configuration collides when any point lies in any obstacle's bounding box
(Table 2: X_min <= P_x <= X_max and the same for y and z).

Every function takes a batch of configurations ``q`` of shape ``(..., n)`` and
works on all points and all boxes at once; SI units.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.errors import InputError

LINK_MODELS = ("points", "cylinder")
GEOMETRY_KINDS = ("boxes", "exact")


@dataclasses.dataclass(frozen=True)
class LinkPointModel:
    """Where the query points sit on the links.

    Attributes:
        link_model: ``points`` (on the axis) or ``cylinder`` (circles on the surface).
        points_per_m: Axis points per metre of link (the paper: 1000, i.e. 20
            points on a 20 mm link); at least 2 per link (its two ends).
        circle_points: Points per circle of the ``cylinder`` model.
        skip_base_link: Leave out link 1, which never moves (a base link in
            an obstacle is an infeasible scene, reported before solving).
    """

    link_model: str = "points"
    points_per_m: float = 1000.0
    circle_points: int = 8
    skip_base_link: bool = False

    def __post_init__(self):
        if self.link_model not in LINK_MODELS:
            raise InputError("link_model", self.link_model, f"is not one of {list(LINK_MODELS)}")
        if not (math.isfinite(self.points_per_m) and self.points_per_m > 0):
            raise InputError("points_per_m", self.points_per_m, "must be finite and > 0")
        if self.circle_points < 3:
            raise InputError("circle_points", self.circle_points, "must be >= 3")


def _axis_weights(arm: Arm, model: LinkPointModel) -> list[np.ndarray]:
    """Per link, the fractions t in [0, 1] of its axis points (both ends included)."""
    arm = as_arm(arm)
    return _weights(arm.link_lengths_m, model.points_per_m)


@functools.lru_cache(maxsize=64)
def _weights(lengths_m: tuple[float, ...], points_per_m: float) -> list[np.ndarray]:
    out = []
    for length in lengths_m:
        n = max(2, int(round(length * points_per_m)))
        w = np.linspace(0.0, 1.0, n)
        w.setflags(write=False)
        out.append(w)
    return out


def link_points(arm: Arm, q: np.ndarray, model: LinkPointModel = LinkPointModel()) -> tuple[np.ndarray, np.ndarray]:
    """The query points on every link for a batch of configurations.

    Args:
        arm: The arm.
        q: Joint angles, shape ``(..., n)`` (rad).
        model: The point model.

    Returns:
        ``(points, link_index)``: points of shape ``(..., P, 3)`` (m) and, for
        each of the P points, the 0-based index of its link.
    """
    arm = as_arm(arm)
    return link_points_from_centres(arm, arm.joint_centres(q), model)


def link_points_from_centres(arm: Arm, centres: np.ndarray, model: LinkPointModel = LinkPointModel()):
    """``link_points`` from already computed ``joint_centres`` (..., num_links + 1, 3)."""
    arm = as_arm(arm)
    a, b = centres[..., :-1, :], centres[..., 1:, :]
    pts, owner = [], []
    first = 1 if model.skip_base_link else 0
    for k, t in enumerate(_axis_weights(arm, model)):
        if k < first:
            continue
        t = t[:, None]
        axis_pts = a[..., k, None, :] * (1 - t) + b[..., k, None, :] * t  # (..., n_k, 3)
        if model.link_model == "cylinder":
            d = b[..., k, :] - a[..., k, :]
            u = d / np.linalg.norm(d, axis=-1, keepdims=True)
            # Two unit vectors perpendicular to the link axis.
            helper = np.where(np.abs(u[..., 2:3]) < 0.9, np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
            e1 = np.cross(u, helper)
            e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
            e2 = np.cross(u, e1)
            ang = 2 * math.pi * np.arange(model.circle_points) / model.circle_points
            ring = arm.link_radius_m * (
                np.cos(ang)[:, None] * e1[..., None, :] + np.sin(ang)[:, None] * e2[..., None, :]
            )  # (..., c, 3)
            surface = axis_pts[..., :, None, :] + ring[..., None, :, :]  # (..., n_k, c, 3)
            axis_pts = surface.reshape(surface.shape[:-3] + (-1, 3))
        pts.append(axis_pts)
        owner.append(np.full(axis_pts.shape[-2], k))
    return np.concatenate(pts, axis=-2), np.concatenate(owner)


def points_in_boxes(points: np.ndarray, lower_m: np.ndarray, upper_m: np.ndarray) -> np.ndarray:
    """Table 2 for every point and every box.

    Args:
        points: Shape ``(..., P, 3)``.
        lower_m: Box lower corners (X_min, Y_min, Z_min), shape ``(B, 3)``.
        upper_m: Box upper corners, shape ``(B, 3)``.

    Returns:
        Booleans of shape ``(..., P, B)``: point p lies in box b (bounds included).
    """
    p = np.asarray(points, dtype=float)
    lower_m, upper_m = np.asarray(lower_m, dtype=float), np.asarray(upper_m, dtype=float)
    out = np.empty(p.shape[:-1] + (len(lower_m),), dtype=bool)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    for b, (lo, hi) in enumerate(zip(lower_m, upper_m)):
        out[..., b] = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1]) & (z >= lo[2]) & (z <= hi[2])
    return out


def colliding_points(
    arm: Arm,
    q: np.ndarray,
    lower_m: np.ndarray,
    upper_m: np.ndarray,
    model: LinkPointModel = LinkPointModel(),
) -> np.ndarray:
    """The number m of collisions of Eq. (6): (point, box) pairs with the point inside the box.

    Returns:
        Integer counts of shape ``q.shape[:-1]``.
    """
    arm = as_arm(arm)
    if len(lower_m) == 0:
        return np.zeros(np.shape(q)[:-1], dtype=int)
    pts, _ = link_points(arm, q, model)
    return points_in_boxes(pts, lower_m, upper_m).sum(axis=(-1, -2))


def penalty_objective_mm2(
    arm: Arm,
    q: np.ndarray,
    p_W_target: np.ndarray,
    lower_m: np.ndarray,
    upper_m: np.ndarray,
    *,
    model: LinkPointModel = LinkPointModel(),
    penalty: float = 100.0,
) -> np.ndarray:
    """Eq. (6): f = (E_x - P_x)^2 + (E_y - P_y)^2 + (E_z - P_z)^2 + sum_i C_i, in mm^2.

    The distance is in mm (the paper's scale, on which its penalty C_i = 100
    was chosen), and every colliding (point, box) pair adds ``penalty``.

    Returns:
        f of shape ``q.shape[:-1]``.
    """
    arm = as_arm(arm)
    centres = arm.joint_centres(q)  # the last one is the tip E
    e = (centres[..., -1, :] - np.asarray(p_W_target, dtype=float)) * 1000.0
    f = np.sum(e * e, axis=-1)
    if len(lower_m):
        pts, _ = link_points_from_centres(arm, centres, model)
        f = f + penalty * points_in_boxes(pts, lower_m, upper_m).sum(axis=(-1, -2))
    return f


def validate_collision_config(cfg, *, prefix: str = "collision") -> None:
    """Check a scenario's ``collision`` section; errors name ``prefix.field``."""
    if cfg.link_model not in LINK_MODELS:
        raise InputError(f"{prefix}.link_model", cfg.link_model, f"is not one of {list(LINK_MODELS)}")
    if cfg.geometry not in GEOMETRY_KINDS:
        raise InputError(f"{prefix}.geometry", cfg.geometry, f"is not one of {list(GEOMETRY_KINDS)}")
    if not cfg.points_per_mm > 0:
        raise InputError(f"{prefix}.points_per_mm", cfg.points_per_mm, "must be > 0")
    if cfg.circle_points < 3:
        raise InputError(f"{prefix}.circle_points", cfg.circle_points, "must be >= 3")
    if not cfg.box_penalty > 0:
        raise InputError(f"{prefix}.box_penalty", cfg.box_penalty, "must be > 0")
    if not cfg.clearance_mm > 0:
        raise InputError(f"{prefix}.clearance_mm", cfg.clearance_mm, "must be > 0")
