"""Obstacle solids and the paper's bounding boxes (Sect. 2.2, Fig. 3).

A ``Primitive`` is one solid (sphere, cylinder, cone, box) with a pose; its
boundary is sampled and enclosed in an axis-aligned ``BoundingBox`` (its
extremum coordinates; eight vertices and six facets, as the paper builds it
with a convex hull).  ``ObstacleGeometry`` is what the plant welds to the world.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import Box, Convex, Cylinder, InMemoryMesh, Shape, Sphere
from pydrake.math import RigidTransform

_CONE_SIDES = 48


SHAPE_RGBA = (0.25, 0.45, 0.85, 0.9)


BOX_RGBA = (0.9, 0.2, 0.2, 0.15)


# Box facets as vertex indices (vertex i has bit 0 -> x, bit 1 -> y, bit 2 -> z
# at the upper bound), counter-clockwise seen from outside.
_BOX_FACETS = np.array(
    [
        [0, 2, 3, 1],  # z min
        [4, 5, 7, 6],  # z max
        [0, 1, 5, 4],  # y min
        [2, 6, 7, 3],  # y max
        [0, 4, 6, 2],  # x min
        [1, 3, 7, 5],  # x max
    ]
)


def _unit_perp(d: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The unit component of ``d`` perpendicular to the unit ``axis`` (0 if parallel)."""
    v = d - (d @ axis) * axis
    n = np.linalg.norm(v)
    return v / n if n > 1e-12 else np.zeros(3)


@dataclasses.dataclass(frozen=True)
class ObstacleGeometry:
    """One piece of obstacle geometry welded to the world.

    Attributes:
        name: Unique geometry name (shown in collision reports).
        shape: A pydrake shape (``Box``, ``Sphere``, ``Cylinder``, ``Convex`` ...).
        X_WG: Pose of the shape in the world (metres).
        rgba: Display colour.
        collision: Whether it takes part in collision queries (a drawing-only
            piece, such as the true shape behind a bounding box, sets False).
    """

    name: str
    shape: Shape
    X_WG: RigidTransform
    rgba: tuple[float, float, float, float] = (0.3, 0.5, 0.8, 0.6)
    collision: bool = True


@dataclasses.dataclass(frozen=True)
class Primitive:
    """One solid: a sphere, cylinder, cone or box with a pose (SI units).

    Attributes:
        name: Unique name (a composite's parts are ``<obstacle>/<part>``).
        kind: ``sphere``, ``cylinder``, ``cone`` or ``box``.
        X_WG: Pose of the solid's frame in the world (see the module docstring
            for where each solid's frame is).
        radius_m: Sphere, cylinder radius; cone base radius.
        height_m: Cylinder and cone height.
        size_m: Box edge lengths (x, y, z).
    """

    name: str
    kind: str
    X_WG: RigidTransform
    radius_m: float = 0.0
    height_m: float = 0.0
    size_m: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def centre_m(self) -> np.ndarray:
        return self.X_WG.translation().copy()

    @property
    def R_WG(self) -> np.ndarray:
        return self.X_WG.rotation().matrix()  # type: ignore[return-value]  # pydrake stub: shape-less ndarray

    def to_local(self, p_W: np.ndarray) -> np.ndarray:
        """Points (..., 3) in the world expressed in the solid's frame."""
        p_W = np.asarray(p_W, dtype=float)
        return (p_W - self.centre_m) @ self.R_WG

    def contains(self, p_W: np.ndarray, *, margin_m: float = 0.0) -> np.ndarray:
        """Whether world points (..., 3) lie inside the solid grown by ``margin_m``.

        The margin is exact for spheres and applied per face/axis for the other
        solids (a conservative-enough test for reporting infeasible targets).
        """
        p = self.to_local(p_W)
        x, y, z = p[..., 0], p[..., 1], p[..., 2]
        m = margin_m
        if self.kind == "sphere":
            return np.linalg.norm(p, axis=-1) <= self.radius_m + m
        if self.kind == "cylinder":
            return (np.hypot(x, y) <= self.radius_m + m) & (np.abs(z) <= self.height_m / 2 + m)
        if self.kind == "cone":
            r_at_z = self.radius_m * (1.0 - z / self.height_m)
            return (z >= -m) & (z <= self.height_m + m) & (np.hypot(x, y) <= np.maximum(r_at_z, 0.0) + m)
        half = np.asarray(self.size_m) / 2
        return np.all(np.abs(p) <= half + m, axis=-1)

    def support_point(self, d_W: np.ndarray) -> np.ndarray:
        """The boundary point farthest along the world direction ``d_W``."""
        d = np.asarray(d_W, dtype=float)
        c, R = self.centre_m, self.R_WG
        if self.kind == "sphere":
            return c + self.radius_m * d / np.linalg.norm(d)
        if self.kind == "box":
            half = np.asarray(self.size_m) / 2
            return c + R @ (np.sign(R.T @ d) * half)
        axis = R[:, 2]
        rim = self.radius_m * _unit_perp(d, axis)
        if self.kind == "cylinder":
            ends = [c + axis * self.height_m / 2, c - axis * self.height_m / 2]
            candidates = [e + rim for e in ends]
        else:  # cone
            candidates = [c + rim, c + axis * self.height_m]
        return max(candidates, key=lambda p: float(p @ d))

    def boundary_points(self, spacing_m: float = 1e-3) -> np.ndarray:
        """Points on the solid's boundary, about ``spacing_m`` apart, plus its six support points.

        Returns:
            World points, shape (N, 3).
        """
        local = self._local_boundary(spacing_m)
        pts = local @ self.R_WG.T + self.centre_m
        support = np.array([self.support_point(s * e) for e in np.eye(3) for s in (1.0, -1.0)])
        return np.vstack([pts, support])

    def _local_boundary(self, h: float) -> np.ndarray:
        r, H = self.radius_m, self.height_m
        if self.kind == "sphere":
            n_lat = max(4, int(math.ceil(math.pi * r / h)))
            n_lon = max(8, int(math.ceil(2 * math.pi * r / h)))
            th = np.linspace(0, math.pi, n_lat + 1)
            ph = np.linspace(0, 2 * math.pi, n_lon, endpoint=False)
            T, P = np.meshgrid(th, ph, indexing="ij")
            return r * np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
        if self.kind in ("cylinder", "cone"):
            n_lon = max(8, int(math.ceil(2 * math.pi * r / h)))
            ph = np.linspace(0, 2 * math.pi, n_lon, endpoint=False)
            ring = np.stack([np.cos(ph), np.sin(ph), np.zeros_like(ph)], -1)
            n_ax = max(2, int(math.ceil(H / h)) + 1)
            n_rad = max(2, int(math.ceil(r / h)) + 1)
            radii = np.linspace(0, r, n_rad)
            if self.kind == "cylinder":
                zs = np.linspace(-H / 2, H / 2, n_ax)
                side = [r * ring + [0, 0, z] for z in zs]
                caps = [rr * ring + [0, 0, z] for z in (-H / 2, H / 2) for rr in radii]
            else:
                zs = np.linspace(0, H, n_ax)
                side = [r * (1 - z / H) * ring + [0, 0, z] for z in zs]
                caps = [rr * ring for rr in radii]
            return np.vstack(side + caps)
        half = np.asarray(self.size_m) / 2
        faces = []
        for ax in range(3):
            u, v = [a for a in range(3) if a != ax]
            gu = np.linspace(-half[u], half[u], max(2, int(math.ceil(2 * half[u] / h)) + 1))
            gv = np.linspace(-half[v], half[v], max(2, int(math.ceil(2 * half[v] / h)) + 1))
            U, V = np.meshgrid(gu, gv, indexing="ij")
            for s in (-1.0, 1.0):
                f = np.zeros(U.shape + (3,))
                f[..., ax] = s * half[ax]
                f[..., u], f[..., v] = U, V
                faces.append(f.reshape(-1, 3))
        return np.vstack(faces)

    def shape(self) -> Shape:
        """The exact Drake shape (a cone is a convex mesh circumscribing it)."""
        if self.kind == "sphere":
            return Sphere(self.radius_m)
        if self.kind == "cylinder":
            return Cylinder(self.radius_m, self.height_m)
        if self.kind == "box":
            return Box(*self.size_m)
        obj = cone_obj_text(self.radius_m, self.height_m)
        return Convex(InMemoryMesh(mesh_file=MemoryFile(obj, ".obj", f"{self.name}.obj")))


def cone_obj_text(radius_m: float, height_m: float, sides: int = _CONE_SIDES) -> str:
    """Wavefront OBJ of a pyramid circumscribing a cone (base at z = 0, apex at z = height).

    The base polygon's edges are tangent to the base circle (its vertices at
    ``radius / cos(pi / sides)``), so the mesh contains the true cone and a
    distance to the mesh never overstates the distance to the cone (it
    understates it by at most ``radius * (1 / cos(pi / sides) - 1)``, 0.2 % of
    the radius for 48 sides).
    """
    rr = radius_m / math.cos(math.pi / sides)
    lines = [
        f"v {rr * math.cos(2 * math.pi * k / sides):.12g} {rr * math.sin(2 * math.pi * k / sides):.12g} 0"
        for k in range(sides)
    ]
    lines.append(f"v 0 0 {height_m:.12g}")  # apex: vertex sides + 1
    lines.append("v 0 0 0")  # base centre: vertex sides + 2
    apex, base = sides + 1, sides + 2
    for k in range(sides):
        a, b = k + 1, (k + 1) % sides + 1
        lines.append(f"f {a} {b} {apex}")
        lines.append(f"f {b} {a} {base}")
    return "\n".join(lines) + "\n"


@dataclasses.dataclass(frozen=True)
class BoundingBox:
    """The paper's axis-aligned bounding box of one solid (Table 2's input).

    Attributes:
        name: Name of the solid it bounds.
        lower_m: (X_min, Y_min, Z_min) (m).
        upper_m: (X_max, Y_max, Z_max) (m).
    """

    name: str
    lower_m: np.ndarray
    upper_m: np.ndarray

    @property
    def centre_m(self) -> np.ndarray:
        return (self.lower_m + self.upper_m) / 2

    @property
    def size_m(self) -> np.ndarray:
        return self.upper_m - self.lower_m

    @property
    def vertices_m(self) -> np.ndarray:
        """The eight corners, shape (8, 3); corner i takes bit 0/1/2 of i as x/y/z upper."""
        idx = np.arange(8)
        bits = np.stack([(idx >> k) & 1 for k in range(3)], -1).astype(bool)
        return np.where(bits, self.upper_m, self.lower_m)

    @property
    def facets(self) -> np.ndarray:
        """The six faces as rows of four vertex indices into ``vertices_m``."""
        return _BOX_FACETS.copy()

    def contains(self, p_W: np.ndarray) -> np.ndarray:
        """Table 2's test: X_min <= P_x <= X_max and the same for y and z, per point (..., 3)."""
        p = np.asarray(p_W, dtype=float)
        return np.all((p >= self.lower_m) & (p <= self.upper_m), axis=-1)

    def shape(self) -> Box:
        return Box(*self.size_m)

    def pose(self) -> RigidTransform:
        return RigidTransform(self.centre_m)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray


def bounding_box(name: str, points_W: np.ndarray) -> BoundingBox:
    """The box of the extremal coordinates of a point set (Sect. 2.2)."""
    pts = np.asarray(points_W, dtype=float).reshape(-1, 3)
    return BoundingBox(name, pts.min(axis=0), pts.max(axis=0))
