"""A 6-D pose target and its verified answer, shared by every pose IK method.

``ik._pose`` (the ``MathematicalProgram`` formulations) and ``ik._fast_pose``
(the chain kernel) both take a ``PoseTarget`` and return a ``PoseResult``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.math import RollPitchYaw, RotationMatrix

from drake_hyperik.errors import InputError
from drake_hyperik.ik._result import IkResult
from drake_hyperik.units import deg_to_rad, mm_to_m, rad_to_deg

DEFAULT_ORIENTATION_TOLERANCE_DEG = 0.01


@dataclasses.dataclass(frozen=True)
class PoseTarget:
    """A 6-D target of the tool point (SI).

    Attributes:
        p_W_m: Position P of the tool point in the world (m).
        R_WT: Orientation of the tip frame in the world.
        orientation_tolerance_rad: Largest angle between R_WE and R_WT that
            counts as success (> 0); also the orientation constraint's bound.
    """

    p_W_m: np.ndarray
    R_WT: RotationMatrix
    orientation_tolerance_rad: float = math.radians(DEFAULT_ORIENTATION_TOLERANCE_DEG)

    def __post_init__(self):
        p = np.asarray(self.p_W_m, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InputError("position", self.p_W_m, "must be three finite numbers")
        object.__setattr__(self, "p_W_m", p)
        if not isinstance(self.R_WT, RotationMatrix):
            object.__setattr__(self, "R_WT", RotationMatrix(np.asarray(self.R_WT, dtype=float)))
        tol = self.orientation_tolerance_rad
        if not (math.isfinite(tol) and 0 < tol <= math.pi):
            raise InputError("orientation_tolerance_rad", tol, "must be in (0, pi]")

    @classmethod
    def from_mm_deg(
        cls, position_mm, rpy_deg, orientation_tolerance_deg: float = DEFAULT_ORIENTATION_TOLERANCE_DEG
    ) -> "PoseTarget":
        """A target from edge units: position (mm), roll-pitch-yaw (deg), tolerance (deg)."""
        rpy = np.asarray(rpy_deg, dtype=float)
        if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
            raise InputError("rpy_deg", list(np.ravel(rpy_deg)), "must be three finite numbers")
        tol = float(orientation_tolerance_deg)
        if not (math.isfinite(tol) and 0 < tol <= 180):
            raise InputError("orientation_tolerance_deg", tol, "must be in (0, 180]")
        return cls(
            mm_to_m(np.asarray(position_mm, dtype=float)),
            RotationMatrix(RollPitchYaw(deg_to_rad(rpy))),
            deg_to_rad(tol),
        )

    @property
    def rpy_deg(self) -> np.ndarray:
        return rad_to_deg(RollPitchYaw(self.R_WT).vector())


def orientation_error_rad(R_WE: RotationMatrix, R_WT: RotationMatrix) -> float:
    """The angle (rad) of R_WT^T R_WE, accurate near zero (2 atan2(|v|, |w|) of its quaternion)."""
    quat = (R_WT.inverse() @ R_WE).ToQuaternion()
    return 2.0 * math.atan2(float(np.linalg.norm(quat.xyz())), abs(quat.w()))


@dataclasses.dataclass
class PoseResult(IkResult):
    """One pose target's answer, verified in position and orientation.

    Attributes (besides ``IkResult``'s, whose ``error_m`` is the position error and
    ``history_mm2`` the pose error f = |dp|_mm^2 + w angle_rad^2 per evaluation, with
    Nelder-Mead's w or, for the constraint solvers, the default w):
        pose: The target.
        orientation_error_rad: Angle between R_WE and R_WT by Drake FK (rad).
        ee_rpy_rad: Roll-pitch-yaw of the tip frame at ``q`` (rad).
        orientation_weight_mm2: Nelder-Mead's w, when it was used.
    """

    pose: PoseTarget | None = None
    orientation_error_rad: float = math.nan
    ee_rpy_rad: np.ndarray | None = None
    orientation_weight_mm2: float | None = None

    def to_json(self) -> dict:
        out = super().to_json()
        assert self.pose is not None  # every producer sets it
        out["rpy_deg"] = self.pose.rpy_deg.tolist()
        out["orientation_tolerance_deg"] = rad_to_deg(self.pose.orientation_tolerance_rad)
        out["orientation_error_deg"] = rad_to_deg(self.orientation_error_rad)
        out["ee_rpy_deg"] = rad_to_deg(self.ee_rpy_rad).tolist()
        if self.orientation_weight_mm2 is not None:
            out["orientation_weight_mm2_per_rad2"] = self.orientation_weight_mm2
        return out
