"""Approach directions of a capability map: a Fibonacci sphere (or cap), and the tool frames along one.

* ``DirectionSettings`` -- the user's settings (count, tolerance in degrees,
  an optional cone, an optional tool axis), checked where defined; errors
  name the command-line flag.
* ``fibonacci_directions`` -- N unit vectors spread evenly over the sphere
  (or over the cap of half-angle h about an axis): point i at height
  z_i = 1 - (1 - cos h) (i + 1/2) / N on the cap about +z, longitude
  i x the golden angle pi (3 - sqrt 5), then turned onto the cone's axis.
* ``tool_frames`` -- rotations R_WT whose tool axis R_WT t points along a
  direction d, one per roll about d (the cheap stage's pose targets).
* ``directions_json`` -- the table saved beside a map's chunks
  (``directions.json``): a row's ``directions_reached`` indexes it.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import cast

import numpy as np

from drake_hyperik.errors import InputError

MAX_DIRECTIONS = 1000
GOLDEN_ANGLE_RAD = math.pi * (3.0 - math.sqrt(5.0))


def _vector(flag: str, v) -> tuple[float, float, float]:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise InputError(flag, v, "must be three numbers") from None
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        raise InputError(flag, list(np.atleast_1d(v)), "must be a non-zero finite 3-vector")
    a = a / np.linalg.norm(a)
    return cast("tuple[float, float, float]", tuple(float(x) for x in a))


@dataclasses.dataclass(frozen=True)
class DirectionSettings:
    """The approach directions of a capability map (edge units: degrees).

    Attributes:
        count: N, the directions per grid point (``--directions``), 1 .. MAX_DIRECTIONS.
        tolerance_deg: Largest angle (deg) between the tool axis and a
            direction for it to count as reached (``--direction-tolerance-deg``), in (0, 180].
        cone_axis: The cone's axis (unit, world), or None for the whole sphere (``--cone``).
        cone_half_angle_deg: The cone's half-angle (deg), in (0, 180].
        tool_axis: The tool axis in the tool frame (unit), or None for the
            arm's own (``--tool-axis``; a model arm only, as ``arm.tool_axis``).
    """

    count: int
    tolerance_deg: float = 10.0
    cone_axis: tuple[float, float, float] | None = None
    cone_half_angle_deg: float = 180.0
    tool_axis: tuple[float, float, float] | None = None

    def __post_init__(self):
        if isinstance(self.count, bool) or not isinstance(self.count, int) or not 1 <= self.count <= MAX_DIRECTIONS:
            raise InputError("--directions", self.count, f"must be an integer in [1, {MAX_DIRECTIONS}]")
        t = self.tolerance_deg
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not (math.isfinite(t) and 0 < t <= 180):
            raise InputError("--direction-tolerance-deg", t, "must be a number in (0, 180] (deg)")
        object.__setattr__(self, "tolerance_deg", float(t))
        if self.cone_axis is not None:
            object.__setattr__(self, "cone_axis", _vector("--cone", self.cone_axis))
            h = self.cone_half_angle_deg
            if isinstance(h, bool) or not isinstance(h, (int, float)) or not (math.isfinite(h) and 0 < h <= 180):
                raise InputError("--cone", h, "HALF_ANGLE_DEG must be a number in (0, 180] (deg)")
            object.__setattr__(self, "cone_half_angle_deg", float(h))
        if self.tool_axis is not None:
            object.__setattr__(self, "tool_axis", _vector("--tool-axis", self.tool_axis))

    @property
    def tolerance_rad(self) -> float:
        return math.radians(self.tolerance_deg)

    def vectors(self) -> np.ndarray:
        """The (N, 3) unit directions (world)."""
        if self.cone_axis is None:
            return fibonacci_directions(self.count)
        return fibonacci_directions(
            self.count, axis=self.cone_axis, half_angle_rad=math.radians(self.cone_half_angle_deg)
        )

    def manifest(self) -> dict:
        """The settings a map depends on (JSON-ready)."""
        return {
            "count": self.count,
            "tolerance_deg": self.tolerance_deg,
            "cone_axis": list(self.cone_axis) if self.cone_axis else None,
            "cone_half_angle_deg": self.cone_half_angle_deg if self.cone_axis else None,
            "tool_axis": list(self.tool_axis) if self.tool_axis else None,
        }


def rotation_onto(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The rotation R of least angle with R a = b (unit vectors); a half turn about a normal when opposite."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    v, c = np.cross(a, b), float(np.dot(a, b))
    if c < -1.0 + 1e-12:  # opposite: a half turn about any axis normal to a
        n = np.cross(a, [1.0, 0.0, 0.0])
        if np.linalg.norm(n) < 1e-6:
            n = np.cross(a, [0.0, 1.0, 0.0])
        n /= np.linalg.norm(n)
        return 2.0 * np.outer(n, n) - np.eye(3)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)


def fibonacci_directions(n: int, *, axis=(0.0, 0.0, 1.0), half_angle_rad: float = math.pi) -> np.ndarray:
    """``n`` unit vectors spread evenly over the cap of ``half_angle_rad`` about ``axis`` (the sphere: pi)."""
    i = np.arange(n) + 0.5
    z = 1.0 - (1.0 - math.cos(half_angle_rad)) * i / n
    r = np.sqrt(np.clip(1.0 - z * z, 0.0, None))
    phi = GOLDEN_ANGLE_RAD * np.arange(n)
    d = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    R = rotation_onto(np.array([0.0, 0.0, 1.0]), np.asarray(axis, float) / np.linalg.norm(axis))
    d = d @ R.T
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def tool_frames(direction: np.ndarray, tool_axis: np.ndarray, rolls: int) -> list[np.ndarray]:
    """Rotations R_WT with R_WT ``tool_axis`` = ``direction``, at ``rolls`` even rolls about it."""
    d = np.asarray(direction, float)
    base = rotation_onto(np.asarray(tool_axis, float), d)
    K = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
    out = []
    for k in range(rolls):
        t = 2.0 * math.pi * k / rolls
        out.append((np.eye(3) + math.sin(t) * K + (1.0 - math.cos(t)) * K @ K) @ base)
    return out


def directions_json(settings: DirectionSettings, out_dir: str | Path) -> Path:
    """Write the directions table ``<out_dir>/directions.json`` (index, unit vector, settings)."""
    path = Path(out_dir) / "directions.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    table = {"settings": settings.manifest(), "directions": [[float(v) for v in d] for d in settings.vectors()]}
    tmp = path.with_name(".directions.json.tmp")
    tmp.write_text(json.dumps(table, indent=1))
    tmp.replace(path)
    return path


def read_directions(out_dir: str | Path) -> np.ndarray:
    """The (N, 3) directions of a capability map folder (``directions.json``)."""
    path = Path(out_dir) / "directions.json"
    if not path.is_file():
        raise InputError(None, None, "is missing (not a capability map folder?)", file=str(path))
    return np.asarray(json.loads(path.read_text())["directions"], dtype=float)


def pose_starts(fs, p, goals, axes, lower, upper, *, rng, focus: tuple[int, int]) -> np.ndarray:
    """Pose-LM answers towards ``p`` along approach directions: starts for a position-only solve (plant positions).

    Args:
        fs: The arm's ``ik._fast.FastSolver``.
        p: The target (m).
        goals: (G, 12) pose targets without their position (three zeros, then R_WT row-major).
        axes: (G, 3) the direction of each goal; the goals nearest the way from ``p`` to the closest
            of the bounding boxes ``lower``/``upper`` (m) come first.
        rng: Draws one uniform start per goal (``focus[1]`` for each of the first ``focus[0]``).
    """
    order = np.arange(len(axes))
    if len(lower):
        near = np.clip(p, lower, upper) - p  # to the closest point of each bounding box
        dist = np.linalg.norm(near, axis=1)
        k = int(np.argmin(dist))
        if dist[k] > 0:
            order = np.argsort(-(axes @ (near[k] / dist[k])), kind="stable")
    order = np.concatenate([np.repeat(order[: focus[0]], focus[1]), order[focus[0] :]])
    starts = fs.start_lo + fs.start_span * rng.random((len(order), fs.nq))
    out = np.empty_like(starts)
    offset = np.concatenate([p, np.zeros(9)])
    for i, j in enumerate(order):
        q, _, _, _ = fs.local(
            goals[j] + offset, fs.to_chain(starts[i]), max_iterations=40, converge_m=1e-13, converge_rad=1e-12
        )
        out[i] = fs.to_plant(q)
    return out
