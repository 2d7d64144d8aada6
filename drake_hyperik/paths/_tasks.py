"""Task-space paths of the end-effector: straight line, circle, semicircle, polyline.

A ``TaskPath`` is a curve in the world built from line segments and circular
arcs, with ``N`` waypoints on it (the paper's "series of points", Sect. 3.2).
Scenario files give paths in millimetres (``PathConfig``); everything here is
SI (metres) once built.

* ``line``: ``points_mm`` = [start, end]; waypoints evenly spaced, both ends
  included.
* ``circle``: ``centre_mm``, ``radius_mm``, plane ``normal`` and
  ``start_direction`` (projected into the plane); waypoints evenly spaced in
  angle over a full turn, counter-clockwise about the normal, the last equal to
  the first (the path closes).
* ``semicircle``: as ``circle``, half a turn, both ends included.
* ``polyline``: ``points_mm`` = vertices; every vertex is a waypoint and the
  remaining waypoints are shared among the segments in proportion to length
  (evenly spaced on each segment), so corners are never cut.

Besides the waypoints, a path measures how far a point lies from the curve
between two consecutive waypoints (``piece_distance_m``): the end-effector's
deviation from the task path between waypoints.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from drake_hyperik.errors import InputError
from drake_hyperik.units import MM

PATH_TYPES = ("line", "circle", "semicircle", "polyline")
_PIECE_SAMPLES = 64  # chord samples of one piece; sagitta error ~ R (dphi / 64)^2 / 8


@dataclasses.dataclass
class TaskPath:
    """A task-space path and its waypoints (SI).

    Attributes:
        name: Name of the path.
        kind: One of ``PATH_TYPES``.
        waypoints_m: Waypoints P_k, shape ``(N, 3)`` (m).
        params: Path parameter s_k in [0, 1] of each waypoint (``point(s)``
            gives the curve), shape ``(N,)``.
        length_m: Length of the curve (m).
        _point: The curve s -> p(s), vectorised over s.
    """

    name: str
    kind: str
    waypoints_m: np.ndarray
    params: np.ndarray
    length_m: float
    _point: Callable[[np.ndarray], np.ndarray] | None = dataclasses.field(repr=False, default=None)

    @property
    def num_waypoints(self) -> int:
        return int(self.waypoints_m.shape[0])

    def point(self, s: np.ndarray) -> np.ndarray:
        """Points of the curve at parameters ``s`` in [0, 1], shape ``(..., 3)`` (m)."""
        assert self._point is not None  # every path builder gives its curve
        return self._point(np.asarray(s, dtype=float))

    def piece_distance_m(self, k: int, p_W: np.ndarray) -> np.ndarray:
        """Distance (m) from points ``p_W`` (shape ``(M, 3)``) to the curve between waypoints k and k+1.

        The piece is sampled with 64 chords (exact for line segments; for arcs
        the error is below ``R (dphi / 64)^2 / 8``).
        """
        s = np.linspace(self.params[k], self.params[k + 1], _PIECE_SAMPLES + 1)
        return _distance_to_polyline(np.atleast_2d(p_W), self.point(s))

    def waypoints_mm(self) -> np.ndarray:
        return self.waypoints_m / MM


def _distance_to_polyline(p: np.ndarray, vertices: np.ndarray) -> np.ndarray:
    """Distance from each point of ``p`` (M, 3) to the polyline through ``vertices`` (V, 3)."""
    a = vertices[:-1][None]  # (1, S, 3)
    ab = (vertices[1:] - vertices[:-1])[None]
    ap = p[:, None, :] - a  # (M, S, 3)
    denom = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum(ap * ab, axis=-1) / denom, 0.0, 1.0)
    d = np.linalg.norm(ap - t[..., None] * ab, axis=-1)
    return d.min(axis=1)


def _vec3(value, field: str, *, nonzero: bool = False) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InputError(field, value, "must be three finite numbers [x, y, z]")
    if nonzero and np.linalg.norm(v) == 0:
        raise InputError(field, value, "must be a non-zero vector")
    return v


def _check_count(count: int, field: str, least: int):
    if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < least:
        raise InputError(field, count, f"must be an integer >= {least}")


def line_path(start_m, end_m, count: int, *, name: str = "line") -> TaskPath:
    """A straight line from ``start_m`` to ``end_m`` with ``count`` evenly spaced waypoints."""
    _check_count(count, "waypoints", 2)
    a, b = _vec3(start_m, "points_mm[0]"), _vec3(end_m, "points_mm[1]")
    length = float(np.linalg.norm(b - a))
    if length == 0:
        raise InputError("points_mm", [a.tolist(), b.tolist()], "start and end must differ")

    def point(s):
        return a + np.asarray(s)[..., None] * (b - a)

    s = np.linspace(0.0, 1.0, count)
    return TaskPath(name, "line", point(s), s, length, point)


def _arc_path(centre_m, radius_m, normal, start_direction, count, turn, kind, name):
    c = _vec3(centre_m, "centre_mm")
    if not math.isfinite(radius_m) or radius_m <= 0:
        raise InputError("radius_mm", radius_m / MM, "must be > 0")
    nrm = _vec3(normal, "normal", nonzero=True)
    nrm = nrm / np.linalg.norm(nrm)
    d = _vec3(start_direction, "start_direction", nonzero=True)
    u = d - (d @ nrm) * nrm
    if np.linalg.norm(u) < 1e-9 * np.linalg.norm(d):
        raise InputError("start_direction", list(start_direction), "must not be parallel to the normal")
    u = u / np.linalg.norm(u)
    v = np.cross(nrm, u)

    def point(s):
        phi = turn * np.asarray(s)[..., None]
        return c + radius_m * (np.cos(phi) * u + np.sin(phi) * v)

    s = np.linspace(0.0, 1.0, count)
    return TaskPath(name, kind, point(s), s, float(turn * radius_m), point)


def circle_path(
    centre_m, radius_m: float, count: int, *, normal=(0, 0, 1), start_direction=(1, 0, 0), name: str = "circle"
) -> TaskPath:
    """A full circle, counter-clockwise about ``normal``, from ``centre + radius * start_direction``.

    The ``count`` waypoints are evenly spaced in angle; the last equals the first.
    """
    _check_count(count, "waypoints", 3)
    return _arc_path(centre_m, radius_m, normal, start_direction, count, 2 * math.pi, "circle", name)


def semicircle_path(
    centre_m, radius_m: float, count: int, *, normal=(0, 0, 1), start_direction=(1, 0, 0), name: str = "semicircle"
) -> TaskPath:
    """Half a circle, counter-clockwise about ``normal``, both ends included."""
    _check_count(count, "waypoints", 2)
    return _arc_path(centre_m, radius_m, normal, start_direction, count, math.pi, "semicircle", name)


def polyline_path(vertices_m: Sequence, count: int, *, name: str = "polyline") -> TaskPath:
    """A polyline through ``vertices_m``; every vertex is a waypoint, the rest shared by length."""
    verts = np.asarray([_vec3(v, f"points_mm[{i}]") for i, v in enumerate(vertices_m)])
    if len(verts) < 2:
        raise InputError("points_mm", [v.tolist() for v in verts], "needs at least two vertices")
    seg = np.linalg.norm(np.diff(verts, axis=0), axis=1)
    for i, length in enumerate(seg):
        if length == 0:
            raise InputError(f"points_mm[{i + 1}]", verts[i + 1].tolist(), "repeats the vertex before it")
    _check_count(count, "waypoints", len(verts))
    total = float(seg.sum())
    cum = np.concatenate([[0.0], np.cumsum(seg)]) / total  # parameter of each vertex
    # Share the count - len(verts) interior points by length (largest remainder).
    extra = count - len(verts)
    quota = extra * seg / total
    share = np.floor(quota).astype(int)
    for i in np.argsort(-(quota - share))[: extra - share.sum()]:
        share[i] += 1
    s_list = [0.0]
    for i, m in enumerate(share):
        s_list.extend(np.linspace(cum[i], cum[i + 1], m + 2)[1:])
    params = np.asarray(s_list)

    def point(s):
        s = np.asarray(s, dtype=float)
        i = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(seg) - 1)
        t = (s - cum[i]) / (cum[i + 1] - cum[i])
        return verts[i] + t[..., None] * (verts[i + 1] - verts[i])

    return TaskPath(name, "polyline", point(params), params, total, point)


def check_path_config(cfg, prefix: str = "", num_positions: int | None = None) -> None:
    """Raise ``InputError`` (field paths under ``prefix``) if a ``PathConfig`` is not a valid path."""
    path_from_config(cfg, prefix=prefix, num_positions=num_positions)


def path_from_config(cfg, *, prefix: str = "", num_positions: int | None = None) -> TaskPath:
    """Build the ``TaskPath`` of a scenario's ``PathConfig`` (mm at the edge, metres inside).

    Args:
        cfg: A ``PathConfig``.
        prefix: Field-path prefix of errors (``paths[0]``).
        num_positions: The arm's joint count, to check ``home_deg``.

    Raises:
        InputError: naming ``prefix.field`` and the bad value.
    """
    try:
        return _build(cfg, num_positions)
    except InputError as e:
        raise e.in_file(None, prefix) if prefix else e from None


def _build(cfg, num_positions):
    if cfg.kind not in PATH_TYPES:
        raise InputError("kind", cfg.kind, f"is not one of {list(PATH_TYPES)}")
    if num_positions is not None and cfg.home_deg and len(cfg.home_deg) != num_positions:
        raise InputError("home_deg", cfg.home_deg, f"needs {num_positions} values (one per joint) or none")
    for name in ("sample_resolution_deg",):
        value = getattr(cfg, name, None)
        if value is not None and (not math.isfinite(value) or value <= 0):
            raise InputError(name, value, "must be > 0")
    solver = getattr(cfg, "solver", "snopt")
    if solver not in ("snopt", "ipopt"):
        raise InputError("solver", solver, "is not one of ['snopt', 'ipopt']")
    name = cfg.name or cfg.kind
    pts = [list(p) for p in cfg.points_mm]
    for i, p in enumerate(pts):
        if len(p) != 3:
            raise InputError(f"points_mm[{i}]", p, "must be [x, y, z] in mm")
    pts_m = [np.asarray(p, dtype=float) * MM for p in pts]
    if cfg.kind == "line":
        if len(pts) != 2:
            raise InputError("points_mm", pts, "a line needs exactly two points: [start, end]")
        return line_path(pts_m[0], pts_m[1], cfg.waypoints, name=name)
    if cfg.kind == "polyline":
        return polyline_path(pts_m, cfg.waypoints, name=name)
    if len(cfg.centre_mm) != 3:
        raise InputError("centre_mm", list(cfg.centre_mm), "must be [x, y, z] in mm")
    if cfg.radius_mm <= 0:
        raise InputError("radius_mm", cfg.radius_mm, "must be > 0")
    make = circle_path if cfg.kind == "circle" else semicircle_path
    return make(
        np.asarray(cfg.centre_mm, dtype=float) * MM,
        cfg.radius_mm * MM,
        cfg.waypoints,
        normal=cfg.normal,
        start_direction=cfg.start_direction,
        name=name,
    )
