"""The tool orientation a path holds: a fixed orientation of the tool frame, or an approach axis.

Along a path the tool frame may have to keep

* a fixed world orientation R_WT: angle(R_WT^T R_WE(q)) <= ``orientation_tolerance_rad``;
* an approach axis a_W: angle(R_WE(q) t_E, a_W) <= ``approach_angle_rad``, with
  t_E the arm's tool axis in the tool frame (``Arm.tool_axis``).

``HeldTool`` states what is asked (SI); ``tool_angles_rad`` measures both angles
at joints ``q`` by Drake forward kinematics of the model's tool frame, the
figures every waypoint and every sample between waypoints are checked with.
The per-waypoint program asks ``PROGRAM_MARGIN`` of each bound, so that the
solver's feasibility slack never takes an answer past the tolerance checked.
"""

from __future__ import annotations

import dataclasses
import math
from typing import cast

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hyperik.ik._pose import orientation_error_rad

# The program's bounds are this fraction of the tolerances checked (see the module docstring).
PROGRAM_MARGIN = 0.9


@dataclasses.dataclass(frozen=True)
class HeldTool:
    """What a path asks of the tool frame's orientation at and between waypoints (SI).

    Attributes:
        orientation_rpy_rad: Fixed world orientation of the tool frame, roll-pitch-yaw
            about the world's x, y, z (rad), as ``PoseTarget``; None: free.
        orientation_tolerance_rad: Largest angle of R_WT^T R_WE (rad).
        approach_axis: World direction the tool axis keeps (unit vector); None: free.
        approach_angle_rad: Largest angle between the tool axis and ``approach_axis`` (rad).
    """

    orientation_rpy_rad: tuple[float, float, float] | None = None
    orientation_tolerance_rad: float = math.radians(1.0)
    approach_axis: tuple[float, float, float] | None = None
    approach_angle_rad: float = math.pi

    @property
    def R_WT(self) -> RotationMatrix | None:
        """The held orientation as a rotation matrix, or None."""
        if self.orientation_rpy_rad is None:
            return None
        return RotationMatrix(RollPitchYaw(np.asarray(self.orientation_rpy_rad, dtype=float)))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray

    def violations(self, orientation_rad: float | None, approach_rad: float | None, where: str) -> list[str]:
        """One sentence per angle above its limit (``where``: "at waypoint 3", "between waypoints")."""
        out = []
        if orientation_rad is not None and not orientation_rad <= self.orientation_tolerance_rad + 1e-12:
            out.append(
                f"orientation error {math.degrees(orientation_rad):.4g} deg {where}, above the "
                f"tolerance {math.degrees(self.orientation_tolerance_rad):g} deg"
            )
        if approach_rad is not None and not approach_rad <= self.approach_angle_rad + 1e-12:
            out.append(
                f"approach angle {math.degrees(approach_rad):.4g} deg {where}, above the "
                f"limit {math.degrees(self.approach_angle_rad):g} deg"
            )
        return out


def tool_angles_rad(model, q, held: HeldTool) -> tuple[float | None, float | None]:
    """``(orientation error, approach angle)`` (rad) at joints ``q`` by Drake FK; None where not asked.

    Args:
        model: The ``ArmModel`` (its tool frame ``tip``).
        q: Joint positions.
        held: What is asked.
    """
    q = np.asarray(q, dtype=float)
    if not np.all(np.isfinite(q)):
        return (
            math.inf if held.orientation_rpy_rad is not None else None,
            math.inf if held.approach_axis is not None else None,
        )
    R_WE = model.tip_transform(q).rotation()
    orientation = (
        None if held.orientation_rpy_rad is None else orientation_error_rad(R_WE, cast(RotationMatrix, held.R_WT))
    )  # set with the rpy
    approach = None
    if held.approach_axis is not None:
        t_W = R_WE.matrix() @ np.asarray(model.arm.tool_axis, dtype=float)
        a_W = np.asarray(held.approach_axis, dtype=float)
        approach = math.acos(max(-1.0, min(1.0, float(t_W @ a_W) / float(np.linalg.norm(a_W)))))
    return orientation, approach
