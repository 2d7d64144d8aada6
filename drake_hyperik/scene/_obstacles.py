"""Obstacles of a cluttered workspace and the paper's bounding boxes (Sect. 2.2).

Four primitives, each a solid with a pose in the world:

* ``sphere`` -- centre at the pose's origin, ``radius``.
* ``cylinder`` -- centred at the origin, axis along the local z axis,
  ``radius`` and ``height`` (as Drake's ``Cylinder``).
* ``cone`` -- base disc centred at the origin in the local x-y plane, apex at
  ``height`` along the local z axis.
* ``box`` -- centred at the origin, edge lengths ``size`` along the local axes.

Three composites the paper draws, built from primitives (local frame at
``position_mm``, turned by ``rpy_deg``):

* ``duct`` -- a rectangular tube open at both ends, running along the local x
  axis: ``size_mm`` = outer (length, width, height), ``wall_mm`` the wall
  thickness; four box walls (``bottom``, ``top``, ``left``, ``right``).
* ``frame`` -- a wall in the local y-z plane with a centred rectangular
  window: ``size_mm`` = outer (thickness, width, height), ``opening_mm`` =
  window (width, height); four box bars.
* ``chamber`` -- closed side walls and a roof around the arm, standing on the
  floor z = 0 of its frame: ``size_mm`` = inner (x, y, z), ``wall_mm`` the
  thickness; inside it a sphere (``radius_mm``) at ``sphere_offset_mm`` on a
  support column (``column_radius_mm``) from the floor up to the sphere's
  centre.

The paper's bounding box of a solid (Table 2's input) is the extremal
coordinates of a point set on the solid's boundary.  The point sets here are
sampled grids plus each solid's support points along +-x, +-y, +-z (boundary
points too), so the box is the solid's exact axis-aligned bounding box and
always contains it.  A composite gets one box per part, never one box around
the whole (a duct's box would swallow its inside).  Each box keeps its eight
vertices and six facets (a box is its own convex hull) for drawing.

Millimetres and degrees at the edge (``ObstacleConfig``), SI inside.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import cast

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from drake_hyperik.errors import InputError
from drake_hyperik.scene._shapes import (
    BOX_RGBA,
    SHAPE_RGBA,
    BoundingBox,
    ObstacleGeometry,
    Primitive,
    bounding_box,
)
from drake_hyperik.units import MM

PRIMITIVE_TYPES = ("sphere", "cylinder", "cone", "box")
COMPOSITE_TYPES = ("duct", "frame", "chamber")
OBSTACLE_TYPES = PRIMITIVE_TYPES + COMPOSITE_TYPES


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """One obstacle of the scenario: its true solids and one bounding box per solid.

    Attributes:
        name: The scenario's name for it.
        kind: One of ``OBSTACLE_TYPES``.
        parts: The primitives it is made of (one for a primitive).
        boxes: ``bounding_box`` of each part, same order.
    """

    name: str
    kind: str
    parts: tuple[Primitive, ...]
    boxes: tuple[BoundingBox, ...]


@dataclasses.dataclass(frozen=True)
class Scene:
    """All obstacles of a scenario, with helpers that turn them into Drake geometry."""

    obstacles: tuple[Obstacle, ...] = ()

    @property
    def parts(self) -> list[Primitive]:
        return [p for ob in self.obstacles for p in ob.parts]

    @property
    def boxes(self) -> list[BoundingBox]:
        return [b for ob in self.obstacles for b in ob.boxes]

    def box_bounds_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corners of every box, shapes (B, 3) and (B, 3)."""
        boxes = self.boxes
        if not boxes:
            return np.zeros((0, 3)), np.zeros((0, 3))
        return np.array([b.lower_m for b in boxes]), np.array([b.upper_m for b in boxes])

    def box_geometry(self, *, collision: bool = True) -> list[ObstacleGeometry]:
        """The bounding boxes as ``Box`` geometry (the constraint formulation's obstacles)."""
        return [ObstacleGeometry(f"{b.name}#box", b.shape(), b.pose(), BOX_RGBA, collision) for b in self.boxes]

    def exact_geometry(self, *, collision: bool = True) -> list[ObstacleGeometry]:
        """The true solids (cone as a circumscribing convex mesh), for verification."""
        return [ObstacleGeometry(p.name, p.shape(), p.X_WG, SHAPE_RGBA, collision) for p in self.parts]

    def drawing_geometry(self, *, collide_with: str = "exact") -> list[ObstacleGeometry]:
        """Shapes and boxes together; only ``collide_with`` (``exact`` or ``boxes``) collides."""
        return self.exact_geometry(collision=collide_with == "exact") + self.box_geometry(
            collision=collide_with == "boxes"
        )

    def parts_containing(self, p_W: np.ndarray, *, margin_m: float = 0.0) -> list[str]:
        """Names of the true solids that contain the point ``p_W``."""
        return [s.name for s in self.parts if bool(s.contains(p_W, margin_m=margin_m))]

    def boxes_containing(self, p_W: np.ndarray) -> list[str]:
        """Names of the solids whose bounding box contains the point ``p_W``."""
        return [b.name for b in self.boxes if bool(b.contains(p_W))]

    def infeasibility(self, arm, p_W_target: np.ndarray, *, clearance_m: float = 0.0) -> str:
        """Why no collision-free solution can exist for this target, or "" if none is known.

        Two reasons are detected: the target lies inside (or within
        ``clearance_m`` of) a true solid, or the base link -- fixed, whatever
        the joints -- passes through one.
        """
        hits = self.parts_containing(p_W_target, margin_m=clearance_m)
        if hits:
            mm = np.round(np.asarray(p_W_target) / MM, 3).tolist()
            return f"target {mm} mm lies inside obstacle {', '.join(hits)}"
        base = np.linspace(0.0, 1.0, 21)[:, None] * arm.shoulder_m
        for s in self.parts:
            if bool(np.any(s.contains(base))):
                return f"the arm's base link lies inside obstacle {s.name}"
        return ""


# --- from scenario configs -------------------------------------------------------

# Fields each type reads (besides name, type, position_mm, rpy_deg).
_FIELDS = {
    "sphere": ("radius_mm",),
    "cylinder": ("radius_mm", "height_mm"),
    "cone": ("radius_mm", "height_mm"),
    "box": ("size_mm",),
    "duct": ("size_mm", "wall_mm"),
    "frame": ("size_mm", "opening_mm"),
    "chamber": ("size_mm", "wall_mm", "radius_mm", "sphere_offset_mm", "column_radius_mm"),
}
_VECTOR_LEN = {"size_mm": 3, "opening_mm": 2, "sphere_offset_mm": 3}


def _is_set(cfg, field: str) -> bool:
    v = getattr(cfg, field)
    return bool(v) if isinstance(v, list) else v != 0


def _validate_one(cfg, where: str):
    t = cfg.kind
    if t not in OBSTACLE_TYPES:
        raise InputError(f"{where}.kind", t, f"is not one of {list(OBSTACLE_TYPES)}")
    for name, n in (("position_mm", 3), ("rpy_deg", 3)):
        v = getattr(cfg, name)
        if len(v) != n or not all(math.isfinite(x) for x in v):
            raise InputError(f"{where}.{name}", v, f"must be {n} finite numbers (a degenerate pose)")
    used = _FIELDS[t]
    for field in ("radius_mm", "height_mm", "size_mm", "opening_mm", "wall_mm", "sphere_offset_mm", "column_radius_mm"):
        if field not in used:
            if _is_set(cfg, field):
                raise InputError(f"{where}.{field}", getattr(cfg, field), f"is not used by a {t}")
            continue
        v = getattr(cfg, field)
        if field in _VECTOR_LEN:
            n = _VECTOR_LEN[field]
            if len(v) != n:
                raise InputError(f"{where}.{field}", v, f"needs {n} values for a {t}")
            if field != "sphere_offset_mm":
                for i, x in enumerate(v):
                    if not x > 0:
                        raise InputError(f"{where}.{field}[{i}]", x, "must be > 0")
        elif not v > 0:
            raise InputError(f"{where}.{field}", v, f"must be > 0 for a {t}")
    size = cfg.size_mm
    if t == "duct":
        for i, axis in ((1, "width"), (2, "height")):
            if 2 * cfg.wall_mm >= size[i]:
                raise InputError(
                    f"{where}.wall_mm",
                    cfg.wall_mm,
                    f"leaves no opening: twice it reaches the {axis} size_mm[{i}] = {size[i]}",
                )
    if t == "frame":
        for i, axis in ((0, "width"), (1, "height")):
            if cfg.opening_mm[i] >= size[i + 1]:
                raise InputError(
                    f"{where}.opening_mm[{i}]",
                    cfg.opening_mm[i],
                    f"must be below the frame's outer {axis} size_mm[{i + 1}] = {size[i + 1]}",
                )
    if t == "chamber":
        off = np.asarray(cfg.sphere_offset_mm)
        half = np.asarray(size) / 2
        if cfg.column_radius_mm >= cfg.radius_mm:
            raise InputError(
                f"{where}.column_radius_mm",
                cfg.column_radius_mm,
                f"must be below the sphere's radius_mm = {cfg.radius_mm}",
            )
        inside = (
            abs(off[0]) + cfg.radius_mm < half[0]
            and abs(off[1]) + cfg.radius_mm < half[1]
            and off[2] - cfg.radius_mm > 0
            and off[2] + cfg.radius_mm < size[2]
        )
        if not inside:
            raise InputError(
                f"{where}.sphere_offset_mm",
                cfg.sphere_offset_mm,
                "puts the sphere outside the chamber or through its floor",
            )


def validate_obstacles(configs: Sequence) -> None:
    """Check obstacle configs; raise ``InputError`` with a field path such as ``obstacles[2].radius_mm``.

    Checks: a known type, a name (unique), a pose of three finite position
    and angle values, every size field the type uses set and > 0, no field
    set that the type does not use (a typo would pass silently), and that a
    composite's parts leave its passage open.
    """
    seen: dict[str, int] = {}
    for i, cfg in enumerate(configs):
        where = f"obstacles[{i}]"
        if not cfg.name:
            raise InputError(f"{where}.name", cfg.name, "must be a non-empty name")
        if "/" in cfg.name or "#" in cfg.name:
            raise InputError(f"{where}.name", cfg.name, "must not contain '/' or '#'")
        if cfg.name in seen:
            raise InputError(f"{where}.name", cfg.name, f"is already the name of obstacles[{seen[cfg.name]}]")
        seen[cfg.name] = i
        _validate_one(cfg, where)


def _pose(cfg) -> RigidTransform:
    rpy = RollPitchYaw(*np.radians(cfg.rpy_deg))
    return RigidTransform(rpy, np.asarray(cfg.position_mm, dtype=float) * MM)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray


def _box_part(name: str, X_WO: RigidTransform, centre_m, size_m) -> Primitive:
    return Primitive(
        name,
        "box",
        X_WO @ RigidTransform(np.asarray(centre_m, dtype=float)),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        size_m=cast("tuple[float, float, float]", tuple(float(s) for s in size_m)),
    )


def _parts(cfg) -> list[Primitive]:
    X = _pose(cfg)
    t, n = cfg.kind, cfg.name
    r, h = cfg.radius_mm * MM, cfg.height_mm * MM
    if t == "sphere":
        return [Primitive(n, t, X, radius_m=r)]
    if t in ("cylinder", "cone"):
        return [Primitive(n, t, X, radius_m=r, height_m=h)]
    size = np.asarray(cfg.size_mm, dtype=float) * MM
    if t == "box":
        return [_box_part(n, X, np.zeros(3), size)]
    if t == "duct":
        L, W, H = size
        w = cfg.wall_mm * MM
        return [
            _box_part(f"{n}/bottom", X, [0, 0, -(H - w) / 2], [L, W, w]),
            _box_part(f"{n}/top", X, [0, 0, (H - w) / 2], [L, W, w]),
            _box_part(f"{n}/left", X, [0, (W - w) / 2, 0], [L, w, H - 2 * w]),
            _box_part(f"{n}/right", X, [0, -(W - w) / 2, 0], [L, w, H - 2 * w]),
        ]
    if t == "frame":
        T, W, H = size
        ow, oh = np.asarray(cfg.opening_mm, dtype=float) * MM
        bar_h, bar_w = (H - oh) / 2, (W - ow) / 2
        return [
            _box_part(f"{n}/bottom", X, [0, 0, -(oh + bar_h) / 2], [T, W, bar_h]),
            _box_part(f"{n}/top", X, [0, 0, (oh + bar_h) / 2], [T, W, bar_h]),
            _box_part(f"{n}/left", X, [0, (ow + bar_w) / 2, 0], [T, bar_w, oh]),
            _box_part(f"{n}/right", X, [0, -(ow + bar_w) / 2, 0], [T, bar_w, oh]),
        ]
    # chamber: inner size (a, b, c) above the floor z = 0, walls of thickness w.
    a, b, c = size
    w = cfg.wall_mm * MM
    off = np.asarray(cfg.sphere_offset_mm, dtype=float) * MM
    col_h = off[2]
    return [
        _box_part(f"{n}/wall_x+", X, [(a + w) / 2, 0, c / 2], [w, b + 2 * w, c]),
        _box_part(f"{n}/wall_x-", X, [-(a + w) / 2, 0, c / 2], [w, b + 2 * w, c]),
        _box_part(f"{n}/wall_y+", X, [0, (b + w) / 2, c / 2], [a, w, c]),
        _box_part(f"{n}/wall_y-", X, [0, -(b + w) / 2, c / 2], [a, w, c]),
        _box_part(f"{n}/roof", X, [0, 0, c + w / 2], [a + 2 * w, b + 2 * w, w]),
        Primitive(f"{n}/sphere", "sphere", X @ RigidTransform(off), radius_m=r),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        Primitive(
            f"{n}/column",
            "cylinder",
            X @ RigidTransform(np.array([off[0], off[1], col_h / 2])),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            radius_m=cfg.column_radius_mm * MM,
            height_m=col_h,
        ),
    ]


def build_obstacle(cfg, *, spacing_m: float = 1e-3) -> Obstacle:
    """One obstacle (validated first) with its parts and their bounding boxes."""
    _validate_one(cfg, "obstacle")
    parts = tuple(_parts(cfg))
    boxes = tuple(bounding_box(p.name, p.boundary_points(spacing_m)) for p in parts)
    return Obstacle(cfg.name, cfg.kind, parts, boxes)


def build_scene(obstacle_configs: Sequence, *, spacing_m: float = 1e-3) -> Scene:
    """The scene of a scenario's ``obstacles`` list (``ObstacleConfig`` items).

    Args:
        obstacle_configs: The obstacle configs, mm and degrees.
        spacing_m: Spacing of the boundary point sets the boxes come from.

    Raises:
        InputError: A bad obstacle, with the field path (``obstacles[i].field``).
    """
    validate_obstacles(obstacle_configs)
    return Scene(tuple(build_obstacle(c, spacing_m=spacing_m) for c in obstacle_configs))
