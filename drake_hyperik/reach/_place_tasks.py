"""The tasks file of ``hyperik place``: task points and optional approach axes, checked.

Format (world frame, millimetres and degrees)::

    # Optional: the largest tool-axis angle to a task's approach_axis (deg).
    approach_angle_deg: 10
    tasks:
      - position_mm: [40, 0, 60]            # world frame (mm)
      - position_mm: [30, 10, 30]
        approach_axis: [0, 0, -1]           # optional: the tool comes in along -z
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import cast

import numpy as np
import yaml

from drake_hyperik.errors import InputError
from drake_hyperik.units import M_TO_MM, mm_to_m

MAX_TASKS = 10_000


@dataclasses.dataclass(frozen=True)
class TaskSet:
    """A tasks file, checked (SI inside).

    Attributes:
        points_m: (T, 3) task points in the world (m).
        axes: Per task its unit approach axis (world) or None.
        approach_angle_rad: Largest tool-axis angle to an approach axis.
        file: Where it came from.
    """

    points_m: tuple[tuple[float, float, float], ...]
    axes: tuple[tuple[float, float, float] | None, ...]
    approach_angle_rad: float
    file: str

    def manifest(self) -> dict:
        return {
            "points_mm": [[v * M_TO_MM for v in p] for p in self.points_m],
            "axes": [list(a) if a else None for a in self.axes],
            "approach_angle_deg": math.degrees(self.approach_angle_rad),
        }


def _vec3(v, field: str, file: str, *, unit: bool = False) -> tuple[float, float, float]:
    ok = (
        isinstance(v, list)
        and len(v) == 3
        and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v)
    )
    if not ok or (unit and not any(v)):
        raise InputError(field, v, "must be [x, y, z], finite" + (" and non-zero" if unit else ""), file=file)
    a = np.asarray(v, float)
    a = a / np.linalg.norm(a) if unit else a
    return cast("tuple[float, float, float]", tuple(float(x) for x in a))


def load_tasks(path: str | Path) -> TaskSet:
    """Read and check a tasks file (module docstring); errors name the file, the field and the value."""
    path, file = Path(path), str(path)
    if not path.is_file():
        raise InputError(None, None, "does not exist" if not path.exists() else "is not a file", file=file)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except yaml.YAMLError as e:
        raise InputError(None, None, f"is not valid YAML: {str(e).splitlines()[0]}", file=file) from None
    if not isinstance(raw, dict):
        raise InputError(None, None, "must be a mapping with tasks (and optionally approach_angle_deg)", file=file)
    for key in raw:
        if key not in ("tasks", "approach_angle_deg"):
            raise InputError(str(key), raw[key], "is an unknown key (known: tasks, approach_angle_deg)", file=file)
    tasks = raw.get("tasks")
    if not isinstance(tasks, list) or not tasks or len(tasks) > MAX_TASKS:
        raise InputError(
            "tasks",
            tasks if not isinstance(tasks, list) else f"<{len(tasks)} tasks>",
            f"must be a list of 1 to {MAX_TASKS} tasks",
            file=file,
        )
    angle = raw.get("approach_angle_deg", 10.0)
    if isinstance(angle, bool) or not isinstance(angle, (int, float)) or not 0 < angle <= 180:
        raise InputError("approach_angle_deg", angle, "must be a number in (0, 180] (deg)", file=file)
    points, axes = [], []
    for i, t in enumerate(tasks):
        if not isinstance(t, dict) or "position_mm" not in t:
            raise InputError(
                f"tasks[{i}]", t, "must be a mapping with position_mm (and optionally approach_axis)", file=file
            )
        for key in t:
            if key not in ("position_mm", "approach_axis"):
                raise InputError(
                    f"tasks[{i}].{key}", t[key], "is an unknown key (known: position_mm, approach_axis)", file=file
                )
        points.append(tuple(mm_to_m(np.asarray(_vec3(t["position_mm"], f"tasks[{i}].position_mm", file))).tolist()))
        axes.append(
            _vec3(t["approach_axis"], f"tasks[{i}].approach_axis", file, unit=True)
            if t.get("approach_axis") is not None
            else None
        )
    return TaskSet(tuple(points), tuple(axes), math.radians(float(angle)), file)
